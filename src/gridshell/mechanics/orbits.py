"""One element per mirror orbit: the energy of a symmetric state from a fraction of its elements.

On the configurations a mirror reduction keeps (:mod:`gridshell.mechanics.symmetry`), an edge
or bending stencil and its mirror images have the same energy, since the energy is mirror
invariant and the state is its own mirror image. So E(q) = sum over orbits of |orbit| E_rep(q)
there, and as the orbit's elements agree as functions of the solver's unknowns r (q = S r), so
do their gradients S^T grad E_e and Hessians S^T H_e S. Newton on the unknowns then needs each
orbit's representative only, with its stiffness scaled by the orbit size: an 8-fold reduction
evaluates and assembles about an eighth of the elements. Values agree with the sum over all
elements up to round-off (the sums run in another order).

The identity holds only for states the mirrors keep. The unknowns' part is symmetric by
construction; the prescribed DOFs, and the components a mirror plane pins, come from the
solver's template and are checked on every evaluation (:meth:`MirrorOrbits.holds`), else the
model evaluates all elements. Positions only: the centreline model without spring joints.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba import njit

from gridshell.mechanics.mirror_images import element_images
from gridshell.mechanics.network import RodNetwork
from gridshell.mechanics.symmetry import symmetry_group
from gridshell.solvers.assembly import DofAssembler
from gridshell.solvers.dofmap import DofMap, node_dofs

#: A mirror keeps a state when its image is within this of it, relative to the network's size
#: (the tolerance the mirror group of the network is found with).
SYMMETRY_TOL = 1e-9


@dataclass(frozen=True)
class MirrorOrbits:
    """The orbit representatives of the edges and stencils under the mirrors that a DOF map's
    configurations keep, with their orbit sizes (``edge_weights``, ``stencil_weights``),
    their DOF rows and the assembler of those rows on the map. ``image``, ``source`` and
    ``sign`` state the symmetry of the DOFs outside the map (prescribed, or pinned by a mirror
    plane): q[image] = sign q[source] for every kept mirror, checked by :meth:`holds`."""

    edges: np.ndarray
    edge_weights: np.ndarray
    stencils: np.ndarray
    stencil_weights: np.ndarray
    element_dofs: list[np.ndarray]
    assembler: DofAssembler
    image: np.ndarray
    source: np.ndarray
    sign: np.ndarray
    tolerance: float

    def holds(self, q: np.ndarray) -> bool:
        """Do the mirrors keep the DOFs of ``q`` outside the map's unknowns?"""
        return _kept(q, self.image, self.source, self.sign, self.tolerance)


@njit(cache=True)
def _kept(q, image, source, sign, tolerance):
    """|q[image] - sign q[source]| <= tolerance everywhere (one pass, every evaluation)."""
    for i in range(image.shape[0]):
        if not abs(q[image[i]] - sign[i] * q[source[i]]) <= tolerance:
            return False
    return True


def mirror_orbits(network: RodNetwork, dofmap: DofMap, n_dofs: int) -> MirrorOrbits | None:
    """The orbits of ``network``'s elements under the mirrors of its symmetry group that keep
    every configuration of ``dofmap`` (position DOFs only, ``n_dofs`` = 3 N), or None when no
    mirror but the identity does."""
    group = symmetry_group(network)
    if len(group) == 1 or n_dofs != 3 * network.n_nodes:
        return None
    # a generic state of the map (zero outside it, which every mirror keeps) shows its mirrors
    generic = dofmap.expand(_generic_unknowns(dofmap.n_reduced), np.zeros(n_dofs))
    scale = max(1.0, float(np.abs(network.rest_positions).max()))
    tolerance = SYMMETRY_TOL * scale
    mirrors = np.array([g for g, _ in group])  # (G, 3, 3), signed permutations
    perms = np.array([perm for _, perm in group])  # (G, N)
    kept = _mirrors_keep(generic.reshape(-1, 3), mirrors, perms, tolerance)
    if kept.sum() == 1:
        return None
    mirrors, perms = mirrors[kept], perms[kept]
    edges, edge_weights = _representatives(network, "edges", perms)
    stencils, stencil_weights = _representatives(network, "stencils", perms)
    element_dofs = [node_dofs(network.edges[edges]), node_dofs(network.stencils[stencils])]
    mapped = np.zeros(n_dofs, dtype=bool)
    mapped[dofmap.full] = True
    nodes = np.flatnonzero(~mapped.reshape(-1, 3).all(axis=1))
    image, source, sign = _dof_images(mirrors[1:], perms[1:], nodes)
    return MirrorOrbits(
        edges=edges,
        edge_weights=edge_weights,
        stencils=stencils,
        stencil_weights=stencil_weights,
        element_dofs=element_dofs,
        assembler=DofAssembler(n_dofs, dofmap, element_dofs),
        image=image,
        source=source,
        sign=sign,
        tolerance=tolerance,
    )


@njit(cache=True)
def _dof_images(mirrors, perms, nodes):
    """(image DOF, source DOF, sign) of the position DOFs of ``nodes`` under the signed
    permutation matrices ``mirrors`` (G, 3, 3) with their node permutations ``perms`` (G, N):
    a state the mirrors keep has x[perm[n], a] = sign x[n, b] with g[a, b] = sign the one
    non-zero of row a. Ordered by mirror, node, coordinate."""
    count = mirrors.shape[0] * nodes.shape[0] * 3
    image = np.empty(count, np.int64)
    source = np.empty(count, np.int64)
    sign = np.empty(count)
    k = 0
    for g in range(mirrors.shape[0]):
        for n in nodes:
            for a in range(3):
                b = np.argmax(np.abs(mirrors[g, a]))
                image[k] = 3 * perms[g, n] + a
                source[k] = 3 * n + b
                sign[k] = mirrors[g, a, b]
                k += 1
    return image, source, sign


@lru_cache(maxsize=64)
def _generic_unknowns(n: int) -> np.ndarray:
    """A fixed generic vector of n unknowns (read-only): no mirror keeps a state by chance."""
    values = np.random.default_rng(0).standard_normal(n)
    values.setflags(write=False)
    return values


@njit(cache=True)
def _mirrors_keep(x, mirrors, perms, tolerance):
    """Per mirror g (G, 3, 3) with node permutation perm: is |x[perm] - x g^T| <= tolerance
    everywhere, for node positions x (N, 3)? (Exact: each image coordinate is one of x's.)"""
    kept = np.empty(mirrors.shape[0], np.bool_)
    for g in range(mirrors.shape[0]):
        kept[g] = True
        for i in range(x.shape[0]):
            for a in range(3):
                image = mirrors[g, a, 0] * x[i, 0] + mirrors[g, a, 1] * x[i, 1]
                image += mirrors[g, a, 2] * x[i, 2]
                if not abs(x[perms[g, i], a] - image) <= tolerance:
                    kept[g] = False
    return kept


def _representatives(network: RodNetwork, family: str, perms: np.ndarray):
    """(index of each orbit's first element, orbit size) of the elements of ``family``
    ("edges" or "stencils") of ``network`` under the mirrors with node permutations ``perms``
    (G, N), the identity among them; an element and its reverse are one element."""
    if len(getattr(network, family)) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    images = element_images(network, family, perms)
    if np.any(images < 0):
        raise ValueError("a mirror of the network's group maps an element onto none")
    first = images.min(axis=0)
    size = np.bincount(first, minlength=images.shape[1])
    representatives = np.flatnonzero(size)  # np.unique(first), without its sort
    return representatives, size[representatives].astype(float)

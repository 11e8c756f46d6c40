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

import numpy as np
from numba import njit

from gridshell.mechanics.network import RodNetwork
from gridshell.mechanics.symmetry import element_images, symmetry_group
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
    generic = dofmap.expand(
        np.random.default_rng(0).standard_normal(dofmap.n_reduced), np.zeros(n_dofs)
    )
    x = generic.reshape(-1, 3)
    scale = max(1.0, float(np.abs(network.rest_positions).max()))
    tolerance = SYMMETRY_TOL * scale
    mirrors = np.array([g for g, _ in group])  # (G, 3, 3), signed permutations
    perms = np.array([perm for _, perm in group])  # (G, N)
    # x[perm] - x g^T for all mirrors at once (exact: each image coordinate is one of x's)
    kept = np.abs(x[perms] - x @ mirrors.transpose(0, 2, 1)).max(axis=(1, 2)) <= tolerance
    if kept.sum() == 1:
        return None
    mirrors, perms = mirrors[kept], perms[kept]
    edges, edge_weights = _representatives(network.edges, perms, network.n_nodes)
    stencils, stencil_weights = _representatives(network.stencils, perms, network.n_nodes)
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


def _dof_images(
    mirrors: np.ndarray, perms: np.ndarray, nodes: np.ndarray
) -> tuple[np.ndarray, ...]:
    """(image DOF, source DOF, sign) of the position DOFs of ``nodes`` under the signed
    permutation matrices ``mirrors`` (G, 3, 3) with their node permutations ``perms`` (G, N):
    a state the mirrors keep has x[perm[n], a] = sign x[n, b] with g[a, b] = sign the one
    non-zero of row a."""
    if not len(mirrors):
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0)
    column = np.argmax(np.abs(mirrors), axis=2)  # (G, 3)
    sign = np.take_along_axis(mirrors, column[:, :, None], axis=2)[:, :, 0]  # (G, 3)
    image = 3 * perms[:, nodes][:, :, None] + np.arange(3)  # (G, n, 3)
    source = 3 * nodes[None, :, None] + column[:, None, :]
    return image.ravel(), source.ravel(), np.broadcast_to(sign[:, None, :], image.shape).ravel()


def _representatives(rows: np.ndarray, perms: np.ndarray, n_nodes: int):
    """(index of each orbit's first element, orbit size) of the elements with node ``rows``
    (k, 2 or 3, ordered along a rod) under the mirrors with node permutations ``perms``
    (G, N), the identity among them; an element and its reverse are one element."""
    if len(rows) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    images = element_images(rows, perms, n_nodes)
    if np.any(images < 0):
        raise ValueError("a mirror of the network's group maps an element onto none")
    first = images.min(axis=0)
    size = np.bincount(first, minlength=len(rows))
    representatives = np.flatnonzero(size)  # np.unique(first), without its sort
    return representatives, size[representatives].astype(float)

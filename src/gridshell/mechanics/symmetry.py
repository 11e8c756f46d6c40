"""Mirror symmetry of a rod network, used to solve on a fundamental domain only.

Every gridshell design is symmetric under x -> -x and y -> -y (the footprint is a mirrored
quarter), and a symmetric design (2h genes) also under x <-> y. The energy is invariant under
these mirrors, so by the principle of symmetric criticality a symmetric equilibrium is an
equilibrium of the energy restricted to symmetric configurations: Newton can work on one
representative node per orbit (with the components its mirrors leave free), which cuts the
unknowns 4- or 8-fold and the factorisation cost even more. The restriction cannot see
asymmetric modes, so stability is certified on the full Hessian (see
:meth:`gridshell.mechanics.base.NetworkModel.free_hessian`).

Twist angles (full model). A mirror g carries edge e onto edge e' = g(e), in the direction of
e' (d = +1) or against it (d = -1), and the edge's reference frame (a1, a2 = t x a1, t) onto
(g a1, g a2, g t). With the reference frames themselves mirror images (a1' = g a1: true of the
flat frames, a1 = up for every edge, and kept by time-parallel transport, which commutes with
g), t' = d g t gives a2' = t' x a1' = d det(g) g a2, since g u x g v = det(g) g (u x v). The
image of the director m1 = cos(theta) a1 + sin(theta) a2 is then cos(s theta) a1' +
sin(s theta) a2' with s = d det(g): the image configuration has theta' = s theta on e'. A
mirror (det = -1) that keeps an edge's direction therefore flips its twist angle's sign and one
that reverses it keeps it; a half turn about z (det = +1) does the opposite. An edge that a
mirror maps onto itself with s = -1 (a rod lying in a mirror plane, the edge at the centre of a
half turn) has zero twist in every symmetric state. The energy is invariant under the map:
kappa_b goes to s g kappa_b and m2 to s g m2, so kappa_1 = m2 . kappa_b is unchanged while
kappa_2 = -m1 . kappa_b and the twist are multiplied by s, and they enter squared (the rods are
naturally straight and untwisted).
"""

from __future__ import annotations

from functools import cache, partial

import numpy as np
from numba import njit

from gridshell.mechanics.mirror_images import element_images, node_matcher
from gridshell.mechanics.network import RodNetwork
from gridshell.solvers.dofmap import DofMap

_SWAP = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
CANDIDATES = [
    np.diag([sx, sy, 1.0]) @ swap
    for swap in (np.eye(3), _SWAP)
    for sx in (1.0, -1.0)
    for sy in (1.0, -1.0)
]
#: _PRODUCT[a][b]: the index in CANDIDATES of CANDIDATES[a] @ CANDIDATES[b] (the identity is 0)
_PRODUCT = [
    [next(k for k, c in enumerate(CANDIDATES) if np.array_equal(a @ b, c)) for b in CANDIDATES]
    for a in CANDIDATES
]


def _is_symmetry(network: RodNetwork, g: np.ndarray, perm: np.ndarray, tol: float) -> bool:
    """Does g (with its node permutation) map the elements onto elements and the prescribed
    ends' final positions onto each other? (A permutation maps distinct elements onto distinct
    ones, so onto all of them.)"""
    for family in ("edges", "stencils"):
        if np.any(element_images(network, family, perm[None, :]) < 0):
            return False
    return _ends_map(network.fixed_nodes, network.fixed_final, perm, g, tol)


@njit(cache=True)
def _ends_map(fixed, final, perm, g, tol):
    """Does the node permutation ``perm`` of the mirror g map the prescribed nodes ``fixed``
    onto prescribed nodes, g carrying each one's final position (``final``, m) onto its image
    node's within ``tol`` per coordinate?"""
    slot = np.full(perm.shape[0], -1, np.int64)
    for k in range(fixed.shape[0]):
        slot[fixed[k]] = k
    for k in range(fixed.shape[0]):
        image = slot[perm[fixed[k]]]
        if image < 0:
            return False
        for a in range(3):
            mirrored = g[a, 0] * final[k, 0] + g[a, 1] * final[k, 1] + g[a, 2] * final[k, 2]
            if not abs(mirrored - final[image, a]) <= tol:
                return False
    return True


def symmetry_group(network: RodNetwork, tol: float = 1e-9) -> list[tuple[np.ndarray, np.ndarray]]:
    """The mirrors (3x3 matrices with their node permutations) that leave the network, its
    prescribed end positions and its elements unchanged; the identity comes first.

    Found once per network and ``tol`` (the stages of a solve ask for it repeatedly); the
    permutations are read-only."""
    return list(network.derived(("symmetry_group", tol), partial(_find_group, tol=tol)))


def _find_group(network: RodNetwork, tol: float) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    """The candidate mirrors that map nodes onto nodes, elements onto elements and prescribed
    ends onto prescribed ends, ``tol`` relative to the network's size (at least 1 m).

    Once the identity passes (it fails where coincident nodes make node matching ambiguous:
    spring joints), the mirrors found form a group, so a candidate is tested only when those
    found so far do not decide it: a product of two found mirrors is one too (its node
    permutation is the product of theirs), and a candidate that failed fails on its whole
    coset (were g h found for a found h, so would g). On a symmetric design four of the
    eight candidates (the identity among them) are tested.
    """
    scale = max(1.0, np.abs(network.rest_positions).max())
    node_permutation = node_matcher(network.rest_positions, tol * scale)
    perms: dict[int, np.ndarray] = {}  # candidate index -> node permutation, of those found
    failed: list[int] = []
    for c, g in enumerate(CANDIDATES):
        if 0 in perms and (c in perms or any(_PRODUCT[f][h] == c for f in failed for h in perms)):
            continue
        perm = node_permutation(g)
        if perm is None or not _is_symmetry(network, g, perm, tol * scale):
            failed.append(c)
            continue
        perms[c] = perm
        while 0 in perms:  # close the group under products
            new = {
                _PRODUCT[a][b]: (a, b) for a in perms for b in perms if _PRODUCT[a][b] not in perms
            }
            if not new:
                break
            for k, (a, b) in new.items():
                perms[k] = perms[a][perms[b]]
    group = [(CANDIDATES[c], perms[c]) for c in sorted(perms)]
    for _, perm in group:
        perm.setflags(write=False)
    return tuple(group)


def _fixed_space(stabiliser: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the vectors all mirrors in ``stabiliser`` (k, 3, 3) leave
    unchanged, as the columns of a (3, 3) array padded with zero columns (read-only: found
    once per set of signed permutation matrices, of which there are few)."""
    exact = np.asarray(stabiliser, dtype=np.int8)
    if not np.array_equal(exact, stabiliser):
        raise ValueError("mirrors must be signed permutation matrices (entries 0 and +-1)")
    return _fixed_space_of(exact.tobytes())


def _fixed_spaces(mirrors: np.ndarray, kinds: np.ndarray) -> np.ndarray:
    """(K, 3, 3): :func:`_fixed_space` of each stabiliser given as a bit mask over ``mirrors``
    (G, 3, 3) in ``kinds`` (K,), found once per group and set of masks (read-only)."""
    return _fixed_spaces_of(np.asarray(mirrors, dtype=float).tobytes(), tuple(kinds.tolist()))


@cache
def _fixed_spaces_of(mirror_bytes: bytes, kinds: tuple[int, ...]) -> np.ndarray:
    mirrors = np.frombuffer(mirror_bytes).reshape(-1, 3, 3)
    bases = np.array(
        [_fixed_space(mirrors[(k >> np.arange(len(mirrors))) & 1 == 1]) for k in kinds]
    )
    bases.setflags(write=False)
    return bases


@cache
def _fixed_space_of(stabiliser_bytes: bytes) -> np.ndarray:
    stabiliser = np.frombuffer(stabiliser_bytes, dtype=np.int8).reshape(-1, 3, 3).astype(float)
    projector = stabiliser.mean(axis=0)
    basis = []
    for e in np.eye(3):
        v = projector @ e
        for b in basis:
            v = v - (b @ v) * b
        if np.linalg.norm(v) > 1e-9:
            basis.append(v / np.linalg.norm(v))
    out = np.zeros((3, 3))
    out[:, : len(basis)] = np.array(basis).T.reshape(3, -1)
    out.setflags(write=False)
    return out


def edge_images(network: RodNetwork, perm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Image edge of every edge under the node permutation ``perm`` of a mirror of the network,
    and +1 where the image runs along the image edge's direction, -1 where against it."""
    n = network.n_nodes
    edges = network.edges
    keys = np.minimum(edges[:, 0], edges[:, 1]) * n + np.maximum(edges[:, 0], edges[:, 1])
    order = np.argsort(keys)
    image = perm[edges]
    wanted = np.minimum(image[:, 0], image[:, 1]) * n + np.maximum(image[:, 0], image[:, 1])
    slot = np.minimum(np.searchsorted(keys[order], wanted), len(keys) - 1)
    target = order[slot]
    if not np.array_equal(keys[target], wanted):
        raise ValueError("the node permutation does not map edges onto edges")
    return target, np.where(edges[target, 0] == image[:, 0], 1, -1)


def mirror_dofs(
    network: RodNetwork, q: np.ndarray, element: tuple[np.ndarray, np.ndarray]
) -> np.ndarray:
    """The mirror image under ``element`` (matrix, node permutation) of a DOF vector: node
    positions, and (when ``q`` has them) edge twist angles, theta' = d det(g) theta on the
    image edge (module docstring; valid where the reference frames are mirror images)."""
    g, perm = element
    n_pos = 3 * network.n_nodes
    out = np.empty_like(q)
    out[:n_pos].reshape(-1, 3)[perm] = q[:n_pos].reshape(-1, 3) @ g.T
    if len(q) > n_pos:
        target, direction = edge_images(network, perm)
        out[n_pos + target] = np.linalg.det(g) * direction * q[n_pos:]
    return out


def _sorted_unique(values: np.ndarray) -> np.ndarray:
    """np.unique of ``values``, in one pass when they are sorted already (free DOFs are)."""
    if np.all(values[1:] >= values[:-1]):
        return values[np.concatenate([[True], values[1:] > values[:-1]])]
    return np.unique(values)


def symmetric_dofmap(
    network: RodNetwork,
    free_dofs: np.ndarray,
    group: list[tuple[np.ndarray, np.ndarray]],
    directors: np.ndarray | None = None,
) -> DofMap:
    """Unknowns of the symmetric configurations: one set per orbit of free nodes (and of free
    twist angles, DOFs from ``3 * n_nodes`` on).

    A node of an orbit gets its position from the orbit representative's unknowns through the
    mirror that carries the representative onto it; components a mirror plane pins (e.g. y on
    the plane y = 0) are not unknowns and keep their (symmetric) value. Twist angles need the
    model's reference directors a1 (E, 3) in ``directors``: the map holds only where they are
    mirror images of each other (ValueError otherwise, or when the free twist angles are not a
    union of orbits).
    """
    mirrors = np.array([g for g, _ in group])  # (G, 3, 3)
    images = np.array([perm for _, perm in group])  # (G, N)
    nodes = _sorted_unique(free_dofs[free_dofs < 3 * network.n_nodes] // 3)
    rep = images[:, nodes].min(axis=0)  # orbit representative
    reps, rep_slot = np.unique(rep, return_inverse=True)
    stabilisers = images[:, reps] == reps  # (G, R)
    # the stabiliser of each representative as a bit mask over the mirrors (G <= 8)
    masks = (stabilisers << np.arange(len(group))[:, None]).sum(axis=0)
    kinds, kind_of_rep = np.unique(masks, return_inverse=True)
    bases = _fixed_spaces(mirrors, kinds)
    basis = bases[kind_of_rep.ravel()]  # (R, 3, 3)
    width = (np.abs(basis).sum(axis=1) > 0).sum(axis=1)  # unknowns per orbit
    offset = np.concatenate([[0], np.cumsum(width)])
    carrier = np.argmax(images[:, rep] == nodes, axis=0)  # mirror: rep -> node
    image = mirrors[carrier] @ basis[rep_slot]  # (n, 3, 3): signed permutations, exact
    nonzero = np.abs(image) > 1e-12
    if np.any(nonzero.sum(axis=2) > 1):
        raise ValueError("mirror map mixes unknowns; not a coordinate symmetry")
    node_idx, axis, column = np.nonzero(nonzero)
    full = 3 * nodes[node_idx] + axis
    reduced = offset[rep_slot[node_idx]] + column
    coef = image[node_idx, axis, column]
    twist = _twist_entries(network, free_dofs, group, directors)
    n_reduced = int(offset[-1]) + twist[3]
    description = (
        f"{len(group)}-fold mirror symmetry: {len(free_dofs)} free DOFs -> {n_reduced} unknowns"
    )
    return DofMap(
        np.concatenate([full, twist[0]]),
        np.concatenate([reduced, offset[-1] + twist[1]]),
        np.concatenate([coef, twist[2]]),
        n_reduced,
        description,
    )


def _twist_entries(
    network: RodNetwork,
    free_dofs: np.ndarray,
    group: list[tuple[np.ndarray, np.ndarray]],
    directors: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """(full DOFs, unknowns, coefficients, unknown count) of the free twist angles: one unknown
    per edge orbit, theta = s theta_rep through the mirror carrying the representative there
    (s of :func:`mirror_dofs`); none for an orbit that a mirror keeping its representative
    reverses (zero twist)."""
    n_pos = 3 * network.n_nodes
    edges = free_dofs[free_dofs >= n_pos] - n_pos
    if not len(edges):
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0), 0
    if directors is None:
        raise ValueError("twist DOFs need the model's reference directors")
    maps = [edge_images(network, perm) for _, perm in group]
    images = np.array([target for target, _ in maps])  # (G, E)
    signs = np.array([np.linalg.det(g) * d for (g, _), (_, d) in zip(group, maps, strict=True)])
    for (g, _), target in zip(group, images, strict=True):
        if np.abs(directors[target] - directors @ g.T).max() > 1e-9:
            raise ValueError("the reference frames are not mirror images of each other")
    if not np.all(np.isin(images[:, edges], edges)):
        raise ValueError("the free twist angles are not mirror invariant (some are held)")
    rep = images[:, edges].min(axis=0)
    reps, slot = np.unique(rep, return_inverse=True)
    zero = np.any((images[:, reps] == reps) & (signs[:, reps] < 0), axis=0)
    unknown = np.cumsum(~zero) - 1
    carrier = np.argmax(images[:, rep] == edges, axis=0)  # mirror: representative -> edge
    keep = ~zero[slot]
    coef = signs[carrier, rep]
    return n_pos + edges[keep], unknown[slot[keep]], coef[keep], int((~zero).sum())

"""Mirror symmetry of a rod network, used to solve on a fundamental domain only.

Every gridshell design is symmetric under x -> -x and y -> -y (the footprint is a mirrored
quarter), and a symmetric design (2h genes) also under x <-> y. The energy is invariant under
these mirrors, so by the principle of symmetric criticality a symmetric equilibrium is an
equilibrium of the energy restricted to symmetric configurations: Newton can work on one
representative node per orbit (with the components its mirrors leave free), which cuts the
unknowns 4- or 8-fold and the factorisation cost even more. The restriction cannot see
asymmetric modes, so stability is certified on the full Hessian (see
:meth:`gridshell.mechanics.base.NetworkModel.free_hessian`). Positions only: the centreline
model.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from gridshell.mechanics.network import RodNetwork
from gridshell.solvers.dofmap import DofMap

_SWAP = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
CANDIDATES = [
    np.diag([sx, sy, 1.0]) @ swap
    for swap in (np.eye(3), _SWAP)
    for sx in (1.0, -1.0)
    for sy in (1.0, -1.0)
]


def _node_permutation(network: RodNetwork, g: np.ndarray, tol: float) -> np.ndarray | None:
    """perm[n] = node at g (rest position of n), or None if g does not map nodes to nodes."""
    rest = network.rest_positions
    dist, perm = cKDTree(rest).query(rest @ g.T)
    return perm if dist.max() <= tol else None


def _element_keys(rows: np.ndarray, n_nodes: int) -> np.ndarray:
    """Sorted integer keys of elements (edges or stencils), independent of their direction
    along the rod: the end nodes are ordered, the middle node (if any) kept."""
    lo, hi = np.minimum(rows[:, 0], rows[:, -1]), np.maximum(rows[:, 0], rows[:, -1])
    mid = rows[:, 1] if rows.shape[1] == 3 else np.zeros(len(rows), dtype=np.int64)
    return np.sort((lo * n_nodes + hi) * n_nodes + mid)


def _is_symmetry(network: RodNetwork, g: np.ndarray, perm: np.ndarray, tol: float) -> bool:
    n = network.n_nodes
    for rows in (network.edges, network.stencils):
        if len(rows) and not np.array_equal(_element_keys(perm[rows], n), _element_keys(rows, n)):
            return False
    slot = np.full(n, -1, dtype=np.int64)
    slot[network.fixed_nodes] = np.arange(len(network.fixed_nodes))
    images = slot[perm[network.fixed_nodes]]
    if np.any(images < 0):
        return False
    return bool(np.abs(network.fixed_final @ g.T - network.fixed_final[images]).max() <= tol)


def symmetry_group(network: RodNetwork, tol: float = 1e-9) -> list[tuple[np.ndarray, np.ndarray]]:
    """The mirrors (3x3 matrices with their node permutations) that leave the network, its
    prescribed end positions and its elements unchanged; the identity comes first."""
    scale = max(1.0, np.abs(network.rest_positions).max())
    group = []
    for g in CANDIDATES:
        perm = _node_permutation(network, g, tol * scale)
        if perm is not None and _is_symmetry(network, g, perm, tol * scale):
            group.append((g, perm))
    return group


def _fixed_space(stabiliser: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the vectors all mirrors in ``stabiliser`` (k, 3, 3) leave
    unchanged, as the columns of a (3, 3) array padded with zero columns."""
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
    return out


def symmetric_dofmap(
    network: RodNetwork, free_dofs: np.ndarray, group: list[tuple[np.ndarray, np.ndarray]]
) -> DofMap:
    """Unknowns of the symmetric configurations: one set per orbit of free nodes.

    A node of an orbit gets its position from the orbit representative's unknowns through the
    mirror that carries the representative onto it; components a mirror plane pins (e.g. y on
    the plane y = 0) are not unknowns and keep their (symmetric) value.
    """
    mirrors = np.array([g for g, _ in group])  # (G, 3, 3)
    images = np.array([perm for _, perm in group])  # (G, N)
    nodes = np.unique(free_dofs[free_dofs < 3 * network.n_nodes] // 3)
    rep = images[:, nodes].min(axis=0)  # orbit representative
    reps, rep_slot = np.unique(rep, return_inverse=True)
    stabilisers = images[:, reps] == reps  # (G, R)
    kinds, kind_of_rep = np.unique(stabilisers.T, axis=0, return_inverse=True)
    bases = np.array([_fixed_space(mirrors[kind]) for kind in kinds])
    basis = bases[kind_of_rep.ravel()]  # (R, 3, 3)
    width = (np.abs(basis).sum(axis=1) > 0).sum(axis=1)  # unknowns per orbit
    offset = np.concatenate([[0], np.cumsum(width)])
    carrier = np.argmax(images[:, rep] == nodes, axis=0)  # mirror: rep -> node
    image = np.einsum("nij,njk->nik", mirrors[carrier], basis[rep_slot])  # (n, 3, 3)
    nonzero = np.abs(image) > 1e-12
    if np.any(nonzero.sum(axis=2) > 1):
        raise ValueError("mirror map mixes unknowns; not a coordinate symmetry")
    node_idx, axis, column = np.nonzero(nonzero)
    full = 3 * nodes[node_idx] + axis
    reduced = offset[rep_slot[node_idx]] + column
    coef = image[node_idx, axis, column]
    description = (
        f"{len(group)}-fold mirror symmetry: {len(free_dofs)} free DOFs -> {offset[-1]} unknowns"
    )
    return DofMap(full, reduced, coef, int(offset[-1]), description)

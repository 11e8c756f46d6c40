"""Axial stretching energy of rod edges (DER, eqs. 5-6).

For an edge with nodes x0, x1, edge vector e = x1 - x0, length l = |e|, rest length lr [m]
and axial stiffness EA [N]:

    E = 1/2 EA (l/lr - 1)^2 lr                              [J]
    dE/de = EA (l/lr - 1) t,  t = e / l                     [N]
    d2E/de2 = EA [(1/lr - 1/l) I + t t^T / l]               [N/m]
    d2E/de dlr = -EA l / lr^2 t                             [N/m]

The last, the mixed derivative of the gradient with respect to the rest length, is what the
sensitivity of an equilibrium to its rest geometry needs
(:func:`stretch_rest_length_derivatives`).

The Hessian is kept exact, so it is indefinite in compression (l < lr); the solver handles
indefiniteness. Element DOF order is [x0 (3), x1 (3)]. A vanishing edge is guarded by
flooring l at ``LENGTH_FLOOR * lr`` in t and 1/l, so results stay finite; the energy itself
always uses the true length.
"""

import numpy as np
from numba import njit

LENGTH_FLOOR = 1e-12
"""Floor of the edge length in t and 1/l, relative to the rest length."""


@njit(cache=True)
def _stretch_into(X, i0, i1, rest_length, EA, k, grads, hessians, want_hessian):
    """Energy [J] of edge (i0, i1) of X; writes grads[k] and, if asked, hessians[k]."""
    ex = X[i1, 0] - X[i0, 0]
    ey = X[i1, 1] - X[i0, 1]
    ez = X[i1, 2] - X[i0, 2]
    length = np.sqrt(ex * ex + ey * ey + ez * ez)
    safe = max(length, LENGTH_FLOOR * rest_length)
    t = (ex / safe, ey / safe, ez / safe)
    strain = length / rest_length - 1.0
    force = EA * strain
    for i in range(3):
        grads[k, i] = -force * t[i]
        grads[k, 3 + i] = force * t[i]
    if want_hessian:
        c_iso = EA * (1.0 / rest_length - 1.0 / safe)
        c_tt = EA / safe
        for i in range(3):
            for j in range(3):
                h = c_tt * t[i] * t[j]
                if i == j:
                    h += c_iso
                hessians[k, i, j] = h
                hessians[k, 3 + i, 3 + j] = h
                hessians[k, i, 3 + j] = -h
                hessians[k, 3 + i, j] = -h
    return 0.5 * EA * strain * strain * rest_length


@njit(cache=True)
def stretch_element(x0, x1, rest_length, EA):
    """Stretching energy [J], gradient (6,) [N] and Hessian (6, 6) [N/m] of one edge.

    x0, x1: (3,) node positions [m]; rest_length [m] > 0; EA: axial stiffness [N].
    """
    X = np.empty((2, 3))
    X[0] = x0
    X[1] = x1
    grads = np.empty((1, 6))
    hessians = np.empty((1, 6, 6))
    energy = _stretch_into(X, 0, 1, rest_length, EA, 0, grads, hessians, True)
    return energy, grads[0], hessians[0]


@njit(cache=True)
def stretch_batch(X, edges, rest_lengths, EA, want_hessian):
    """Stretching of all edges: (total energy [J], grads (m, 6) [N], hessians (m, 6, 6) [N/m]).

    X: (N, 3) node positions [m]; edges: (m, 2) int64 node indices; rest_lengths: (m,) [m],
    all > 0; EA: (m,) per-edge axial stiffness [N] (use ``np.full(m, EA)`` for a uniform rod).
    Row k of grads/hessians is ordered [x_edges[k,0], x_edges[k,1]]. With
    ``want_hessian=False`` the Hessian work is skipped and hessians has shape (0, 6, 6).
    """
    m = edges.shape[0]
    n = X.shape[0]
    if rest_lengths.shape[0] != m or EA.shape[0] != m:
        raise ValueError("rest_lengths and EA must have one entry per edge")
    grads = np.empty((m, 6))
    hessians = np.empty((m if want_hessian else 0, 6, 6))
    energy = 0.0
    for k in range(m):
        i0 = edges[k, 0]
        i1 = edges[k, 1]
        if i0 < 0 or i0 >= n or i1 < 0 or i1 >= n:
            raise IndexError("edge node index out of range")
        if not rest_lengths[k] > 0.0:
            raise ValueError("rest lengths must be positive")
        energy += _stretch_into(X, i0, i1, rest_lengths[k], EA[k], k, grads, hessians, want_hessian)
    return energy, grads, hessians


@njit(cache=True)
def stretch_rest_length_derivatives(X, edges, rest_lengths, EA):
    """d(gradient)/d(rest length) of every edge: (m, 6) [N/m], rows ordered as in
    :func:`stretch_batch` ([x_edges[k,0], x_edges[k,1]]); row k is -EA l / lr^2 (-t, t).

    X: (N, 3) node positions [m]; edges: (m, 2) int64; rest_lengths: (m,) [m] > 0; EA: (m,) [N].
    """
    m = edges.shape[0]
    if rest_lengths.shape[0] != m or EA.shape[0] != m:
        raise ValueError("rest_lengths and EA must have one entry per edge")
    out = np.empty((m, 6))
    for k in range(m):
        i0 = edges[k, 0]
        i1 = edges[k, 1]
        if not rest_lengths[k] > 0.0:
            raise ValueError("rest lengths must be positive")
        ex = X[i1, 0] - X[i0, 0]
        ey = X[i1, 1] - X[i0, 1]
        ez = X[i1, 2] - X[i0, 2]
        length = np.sqrt(ex * ex + ey * ey + ez * ez)
        safe = max(length, LENGTH_FLOOR * rest_lengths[k])
        c = -EA[k] * length / (rest_lengths[k] * rest_lengths[k] * safe)
        out[k, 0], out[k, 1], out[k, 2] = -c * ex, -c * ey, -c * ez
        out[k, 3], out[k, 4], out[k, 5] = c * ex, c * ey, c * ez
    return out


def axial_strain(X, edges, rest_lengths):
    """Axial strain |e|/lr - 1 [-] of every edge, shape (m,); X (N, 3) [m], edges (m, 2)."""
    X = np.asarray(X, dtype=float)
    edges = np.asarray(edges)
    e = X[edges[:, 1]] - X[edges[:, 0]]
    return np.linalg.norm(e, axis=1) / np.asarray(rest_lengths, dtype=float) - 1.0

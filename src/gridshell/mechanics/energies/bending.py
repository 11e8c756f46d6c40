"""Centreline bending of an isotropic, naturally straight rod (DER, eqs. 7-10, positions only).

At an interior node with nodes x0, x1, x2, edges a = x1 - x0, b = x2 - x1, rest Voronoi length
lv = (|a_rest| + |b_rest|)/2 [m] and bending stiffness EI [N m^2]:

    kappa_b = 2 (a x b) / (|a||b| + a.b),   |kappa_b| = 2 tan(phi/2)   (phi: turning angle)
    E = 1/2 EI |kappa_b|^2 / lv = K f(u),   K = 2 EI / lv,   f = (1 - u)/(1 + u) = tan^2(phi/2)

with u = cos(phi) = a.b/(|a||b|). With parallel-transported material frames (zero twist)
this equals the DER energy 1/2 EI (kappa1^2 + kappa2^2) / lv. Because E depends on the
positions only through u, the gradient and the exact Hessian follow from the chain rule:

    dE/da = K f'(u) g_a / |a|,          g_a = b^ - u a^   (and a <-> b for dE/db)
    d2E/da db = K [f'' g_a g_b^T / (|a||b|) + f' (I - a^a^T - b^b^T + u a^ b^T) / (|a||b|)]
    d2E/da2   = K [f'' g_a g_a^T / |a|^2 - f' (g_a a^T + a^ g_a^T + u (I - a^a^T)) / |a|^2]

E is inversely proportional to lv at fixed positions, so the mixed derivative of the gradient
with respect to the rest Voronoi length is d2E/dx dlv = -(dE/dx) / lv
(:func:`bend_voronoi_derivatives`).

f = |a^ - b^|^2 / |a^ + b^|^2 is evaluated in that form, accurate near straight and near the
hairpin alike. Element DOF order is [x0 (3), x1 (3), x2 (3)]; energy [J], gradient [N],
Hessian [N/m].

Guards. Hairpin (phi -> pi): the denominator w = 1 + u = (|a||b| + a.b)/(|a||b|) is floored
at ``HAIRPIN_FLOOR``; below the floor f is continued by its second-order Taylor expansion in
u, so E stays C2, keeps increasing towards phi = pi and is very large but finite there
(about 6 K / HAIRPIN_FLOOR), which the solver's line search rejects. Clamping the kappa_b
denominator alone would instead send E back to zero at phi = pi (a x b vanishes there).
Vanishing edge: |a|, |b| are floored at ``LENGTH_FLOOR * lv``, so everything stays finite.
"""

import numpy as np
from numba import njit

HAIRPIN_FLOOR = 1e-6
"""Floor of 1 + cos(phi); reached at phi = pi - 1.4e-3 rad."""

LENGTH_FLOOR = 1e-12
"""Floor of the edge lengths, relative to the rest Voronoi length."""


@njit(cache=True)
def _tan_half_squared(v, w):
    """f = tan^2(phi/2) and df/du, d2f/du2 from v = 1 - cos(phi), w = 1 + cos(phi).

    Above the hairpin floor f = v / w exactly; below it f is the second-order Taylor
    expansion of (1 - u)/(1 + u) about w = HAIRPIN_FLOOR.
    """
    if w >= HAIRPIN_FLOOR:
        return v / w, -2.0 / (w * w), 4.0 / (w * w * w)
    d = w - HAIRPIN_FLOOR
    f0 = (2.0 - HAIRPIN_FLOOR) / HAIRPIN_FLOOR
    f1 = -2.0 / (HAIRPIN_FLOOR * HAIRPIN_FLOOR)
    f2 = 4.0 / (HAIRPIN_FLOOR * HAIRPIN_FLOOR * HAIRPIN_FLOOR)
    return f0 + f1 * d + 0.5 * f2 * d * d, f1 + f2 * d, f2


@njit(cache=True, inline="always")
def _bend_into(X, i0, i1, i2, voronoi_length, EI, k, grads, hessians, want_hessian, work):
    """Energy [J] of the bend at node i1 of X; writes grads[k] and, if asked, hessians[k].

    work: (4, 3) scratch for a^, b^, g_a, g_b, allocated once by the caller and indexed
    element by element (a row view would cost more in numba than the arithmetic).
    """
    ax = X[i1, 0] - X[i0, 0]
    ay = X[i1, 1] - X[i0, 1]
    az = X[i1, 2] - X[i0, 2]
    bx = X[i2, 0] - X[i1, 0]
    by = X[i2, 1] - X[i1, 1]
    bz = X[i2, 2] - X[i1, 2]
    floor = LENGTH_FLOOR * voronoi_length
    la = max(np.sqrt(ax * ax + ay * ay + az * az), floor)
    lb = max(np.sqrt(bx * bx + by * by + bz * bz), floor)
    ax /= la
    ay /= la
    az /= la
    bx /= lb
    by /= lb
    bz /= lb
    u = ax * bx + ay * by + az * bz
    v = 0.5 * ((ax - bx) ** 2 + (ay - by) ** 2 + (az - bz) ** 2)
    w = 0.5 * ((ax + bx) ** 2 + (ay + by) ** 2 + (az + bz) ** 2)
    f, f1, f2 = _tan_half_squared(v, w)
    K = 2.0 * EI / voronoi_length

    # g_a = b^ - u a^ = (a^ x b^) x a^ and g_b = a^ - u b^ = b^ x (a^ x b^); the cross-product
    # form is exactly zero for parallel edges, so a straight rod has exactly zero force.
    cx = ay * bz - az * by
    cy = az * bx - ax * bz
    cz = ax * by - ay * bx
    ga0, ga1, ga2 = cy * az - cz * ay, cz * ax - cx * az, cx * ay - cy * ax
    gb0, gb1, gb2 = by * cz - bz * cy, bz * cx - bx * cz, bx * cy - by * cx

    sa = K * f1 / la
    sb = K * f1 / lb
    grads[k, 0], grads[k, 1], grads[k, 2] = -sa * ga0, -sa * ga1, -sa * ga2
    grads[k, 3] = sa * ga0 - sb * gb0
    grads[k, 4] = sa * ga1 - sb * gb1
    grads[k, 5] = sa * ga2 - sb * gb2
    grads[k, 6], grads[k, 7], grads[k, 8] = sb * gb0, sb * gb1, sb * gb2
    if want_hessian:
        work[0, 0], work[0, 1], work[0, 2] = ax, ay, az
        work[1, 0], work[1, 1], work[1, 2] = bx, by, bz
        work[2, 0], work[2, 1], work[2, 2] = ga0, ga1, ga2
        work[3, 0], work[3, 1], work[3, 2] = gb0, gb1, gb2
        _bend_hessian_into(work, u, la, lb, K * f1, K * f2, hessians, k)
    return K * f


@njit(cache=True)
def _bend_hessian_into(work, u, la, lb, kf1, kf2, H, k):
    """Fill the 9x9 Hessian H[k] [N/m] from the edge-space blocks E_aa, E_ab, E_bb (see
    module); ``work`` rows are a^, b^, g_a, g_b."""
    caa = kf2 / (la * la)
    cbb = kf2 / (lb * lb)
    cab = kf2 / (la * lb)
    daa = kf1 / (la * la)
    dbb = kf1 / (lb * lb)
    dab = kf1 / (la * lb)
    for i in range(3):
        ai, bi, gai, gbi = work[0, i], work[1, i], work[2, i], work[3, i]
        for j in range(3):
            aj, bj, gaj, gbj = work[0, j], work[1, j], work[2, j], work[3, j]
            delta = 1.0 if i == j else 0.0
            haa = caa * gai * gaj - daa * (gai * aj + ai * gaj + u * (delta - ai * aj))
            hbb = cbb * gbi * gbj - dbb * (gbi * bj + bi * gbj + u * (delta - bi * bj))
            hab = cab * gai * gbj + dab * (delta - ai * aj - bi * bj + u * ai * bj)
            hba = cab * gaj * gbi + dab * (delta - aj * ai - bj * bi + u * aj * bi)
            H[k, i, j] = haa
            H[k, 3 + i, 3 + j] = haa - hab - hba + hbb
            H[k, 6 + i, 6 + j] = hbb
            H[k, i, 3 + j] = H[k, 3 + j, i] = hab - haa
            H[k, i, 6 + j] = H[k, 6 + j, i] = -hab
            H[k, 3 + i, 6 + j] = H[k, 6 + j, 3 + i] = hab - hbb


@njit(cache=True)
def bend_element(x0, x1, x2, voronoi_length, EI):
    """Bending energy [J], gradient (9,) [N] and Hessian (9, 9) [N/m] at node x1.

    x0, x1, x2: (3,) node positions [m]; voronoi_length: rest Voronoi length [m] > 0;
    EI: bending stiffness [N m^2].
    """
    X = np.empty((3, 3))
    X[0] = x0
    X[1] = x1
    X[2] = x2
    grads = np.empty((1, 9))
    hessians = np.empty((1, 9, 9))
    work = np.empty((4, 3))
    energy = _bend_into(X, 0, 1, 2, voronoi_length, EI, 0, grads, hessians, True, work)
    return energy, grads[0], hessians[0]


@njit(cache=True)
def bend_batch(X, triplets, voronoi_lengths, EI, want_hessian):
    """Bending at all interior nodes: (energy [J], grads (s, 9) [N], hessians (s, 9, 9) [N/m]).

    X: (N, 3) node positions [m]; triplets: (s, 3) int64 node indices (x0, x1, x2) along a
    rod; voronoi_lengths: (s,) rest Voronoi lengths [m], all > 0; EI: (s,) per-node bending
    stiffness [N m^2]. Row k of grads/hessians is ordered by triplets[k]. With
    ``want_hessian=False`` the Hessian work is skipped and hessians has shape (0, 9, 9).
    """
    s = triplets.shape[0]
    n = X.shape[0]
    if voronoi_lengths.shape[0] != s or EI.shape[0] != s:
        raise ValueError("voronoi_lengths and EI must have one entry per triplet")
    grads = np.empty((s, 9))
    hessians = np.empty((s if want_hessian else 0, 9, 9))
    work = np.empty((4, 3))
    energy = 0.0
    for k in range(s):
        i0 = triplets[k, 0]
        i1 = triplets[k, 1]
        i2 = triplets[k, 2]
        if min(i0, i1, i2) < 0 or max(i0, i1, i2) >= n:
            raise IndexError("triplet node index out of range")
        if not voronoi_lengths[k] > 0.0:
            raise ValueError("Voronoi lengths must be positive")
        energy += _bend_into(
            X, i0, i1, i2, voronoi_lengths[k], EI[k], k, grads, hessians, want_hessian, work
        )
    return energy, grads, hessians


def bend_voronoi_derivatives(X, triplets, voronoi_lengths, EI):
    """d(gradient)/d(rest Voronoi length) at every interior node: (s, 9) [N/m], rows ordered as
    in :func:`bend_batch`. The energy is K f(u) with K = 2 EI / lv, so this is -grad / lv.

    Arguments as for :func:`bend_batch`.
    """
    grads = bend_batch(X, triplets, voronoi_lengths, EI, False)[1]
    return -grads / np.asarray(voronoi_lengths, dtype=float)[:, None]

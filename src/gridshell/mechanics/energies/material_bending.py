"""Bending through the material curvatures of discrete elastic rods (paper eqs. 7-10).

At an interior node with edges e0 = x1 - x0, e1 = x2 - x1 and material directors m1^j, m2^j
of edge j (see :mod:`gridshell.mechanics.energies.frames`):

    kappa1 = 1/2 (m2^0 + m2^1) . kappa_b,   kappa2 = -1/2 (m1^0 + m1^1) . kappa_b
    E = 1/2 [EI1 (kappa1 - kappa1_bar)^2 + EI2 (kappa2 - kappa2_bar)^2] / lv

with lv the rest Voronoi length [m] and EI1, EI2 the bending stiffnesses [N m^2] about m1, m2
(an anisotropic section has EI1 != EI2). Energy in J, gradient in N (positions) and N m
(twist angles), Hessian in N/m, N and N m.

Differentiation convention (the one the implicit solver uses within a step): the reference
frame of each edge at a perturbed configuration is the time-parallel transport of the given
frame onto the perturbed tangent. The transported director A(e + d) of a vector a
perpendicular to t = e/|e|, with b = t x a and P = I - t t^T, is to second order

    A = a - t (a.d)/l + [(t.d)(a.d) t - 1/2 |P d|^2 a - 1/2 (t x d)(b.d)] / l^2,

which gives the exact gradient and Hessian below (no term is dropped). The material
directors are such transported vectors, with d m/d theta = t x m.

Element DOFs: [x0 (3), theta0, x1 (3), theta1, x2 (3)]. EI1 and EI2 of the batched kernel may
be floats (uniform rod) or (s,) arrays (one value per stencil).
"""

import numpy as np
from numba import njit

from gridshell.mechanics.energies.frames import (
    LENGTH_FLOOR,
    add_binormal_hessian_dot,
    binormal_kinematics,
    combo,
    cross,
    dot,
    edge_vector,
    per_stencil,
    stencil_from_edges,
    unit,
    vec,
)


@njit(cache=True)
def _director_block(W, V, kb, J, t, length, j, Hy):
    """Add to Hy (8, 8) the second derivatives of W(e_j, theta_j) . kappa_b due to W's motion.

    W is a transported director of edge j (weighted sum of m1, m2), V = t x W = dW/dtheta.
    """
    ej = 4 * j
    tj = 3 + 4 * j
    Hy[tj, tj] -= dot(W, kb)
    for side in range(2):
        es = 4 * side
        for i in range(3):
            # d2/(dtheta_j de_side): J_side^T V
            h = 0.0
            # d(t_j . kappa_b)/de_side, used by the position-position cross term
            r = 0.0
            for c in range(3):
                h += J[c, 3 * side + i] * V[c]
                r += J[c, 3 * side + i] * t[c]
            Hy[tj, es + i] += h
            Hy[es + i, tj] += h
            for a in range(3):
                cross_term = -W[a] * r / length
                Hy[ej + a, es + i] += cross_term
                Hy[es + i, ej + a] += cross_term
    kt = cross(kb, t)
    kw = dot(kb, W)
    inv_l2 = 1.0 / (length * length)
    for a in range(3):
        for b in range(3):
            p = (1.0 if a == b else 0.0) - t[a] * t[b]
            Hy[ej + a, ej + b] += inv_l2 * (-kw * p - 0.5 * (kt[a] * V[b] + V[a] * kt[b]))


@njit(cache=True)
def _material_bend_local(
    e0,
    e1,
    theta0,
    theta1,
    a1_0,
    a2_0,
    a1_1,
    a2_1,
    voronoi_length,
    EI1,
    EI2,
    kappa1_bar,
    kappa2_bar,
    want_hessian,
    gy,
    Hy,
    gk,
    gD,
    J,
):
    """Energy [J]; writes gy (8,) and, if asked, Hy (8, 8) in y = [e0, theta0, e1, theta1].

    gk (2, 8), gD (6,) and J (3, 6) are scratch arrays.
    """
    t0, l0 = unit(e0)
    t1, l1 = unit(e1)
    l0 = max(l0, LENGTH_FLOOR)
    l1 = max(l1, LENGTH_FLOOR)
    kb, n, D, alpha, beta = binormal_kinematics(e0, e1, t0, t1, l0, l1, gD, J)
    c0, s0 = np.cos(theta0), np.sin(theta0)
    c1, s1 = np.cos(theta1), np.sin(theta1)
    m1_0 = combo(c0, a1_0, s0, a2_0)
    m2_0 = combo(c0, a2_0, -s0, a1_0)
    m1_1 = combo(c1, a1_1, s1, a2_1)
    m2_1 = combo(c1, a2_1, -s1, a1_1)
    sum_m1 = combo(1.0, m1_0, 1.0, m1_1)
    sum_m2 = combo(1.0, m2_0, 1.0, m2_1)
    kappa1 = 0.5 * dot(sum_m2, kb)
    kappa2 = -0.5 * dot(sum_m1, kb)
    d1 = kappa1 - kappa1_bar
    d2 = kappa2 - kappa2_bar
    energy = 0.5 * (EI1 * d1 * d1 + EI2 * d2 * d2) / voronoi_length

    # gk[0], gk[1]: gradients of kappa1, kappa2 in y (d m/d theta = t x m: m1 -> m2, m2 -> -m1)
    for side in range(2):
        for i in range(3):
            col = 3 * side + i
            gk[0, 4 * side + i] = 0.5 * (
                J[0, col] * sum_m2[0] + J[1, col] * sum_m2[1] + J[2, col] * sum_m2[2]
            )
            gk[1, 4 * side + i] = -0.5 * (
                J[0, col] * sum_m1[0] + J[1, col] * sum_m1[1] + J[2, col] * sum_m1[2]
            )
    gk[0, 3] = -0.5 * dot(m1_0, kb)
    gk[0, 7] = -0.5 * dot(m1_1, kb)
    gk[1, 3] = -0.5 * dot(m2_0, kb)
    gk[1, 7] = -0.5 * dot(m2_1, kb)
    w1 = EI1 * d1 / voronoi_length
    w2 = EI2 * d2 / voronoi_length
    for a in range(8):
        gy[a] = w1 * gk[0, a] + w2 * gk[1, a]
    if not want_hessian:
        return energy

    r1 = EI1 / voronoi_length
    r2 = EI2 / voronoi_length
    for a in range(8):
        for b in range(8):
            Hy[a, b] = r1 * gk[0, a] * gk[0, b] + r2 * gk[1, a] * gk[1, b]
    # w1 kappa1 + w2 kappa2 = sum_j W_j . kappa_b with W_j = 1/2 (w1 m2^j - w2 m1^j)
    W0 = combo(0.5 * w1, m2_0, -0.5 * w2, m1_0)
    W1 = combo(0.5 * w1, m2_1, -0.5 * w2, m1_1)
    V0 = combo(-0.5 * w1, m1_0, -0.5 * w2, m2_0)
    V1 = combo(-0.5 * w1, m1_1, -0.5 * w2, m2_1)
    add_binormal_hessian_dot(
        Hy, combo(1.0, W0, 1.0, W1), e0, e1, t0, t1, l0, l1, n, D, gD, alpha, beta
    )
    _director_block(W0, V0, kb, J, t0, l0, 0, Hy)
    _director_block(W1, V1, kb, J, t1, l1, 1, Hy)
    return energy


@njit(cache=True)
def _scratch():
    """Scratch arrays (gy, Hy, gk, gD, J) of one stencil, reused across a batch."""
    return np.empty(8), np.empty((8, 8)), np.empty((2, 8)), np.empty(6), np.empty((3, 6))


@njit(cache=True)
def material_bend_element(
    x0,
    x1,
    x2,
    theta0,
    theta1,
    a1_0,
    a2_0,
    a1_1,
    a2_1,
    voronoi_length,
    EI1,
    EI2,
    kappa1_bar,
    kappa2_bar,
):
    """Material bending energy [J], gradient (11,) and Hessian (11, 11) at node x1.

    x0, x1, x2: (3,) positions [m]; theta0, theta1: twist angles [rad] of edges x0->x1 and
    x1->x2; a1_j, a2_j: (3,) reference frame of edge j (orthonormal, a1 x a2 = t^j, already
    transported onto the current tangents); voronoi_length: rest Voronoi length [m];
    EI1, EI2: bending stiffnesses [N m^2]; kappa1_bar, kappa2_bar: rest material curvatures.
    """
    gy, Hy, gk, gD, J = _scratch()
    energy = _material_bend_local(
        combo(1.0, x1, -1.0, x0),
        combo(1.0, x2, -1.0, x1),
        theta0,
        theta1,
        a1_0,
        a2_0,
        a1_1,
        a2_1,
        voronoi_length,
        EI1,
        EI2,
        kappa1_bar,
        kappa2_bar,
        True,
        gy,
        Hy,
        gk,
        gD,
        J,
    )
    g = np.empty(11)
    H = np.empty((11, 11))
    stencil_from_edges(gy, Hy, g, H, True)
    return energy, g, H


@njit(cache=True)
def material_bend_batch(
    X, theta, triplets, edge_pairs, A1, A2, voronoi, EI1, EI2, kappa_bar, want_hessian
):
    """Material bending of all stencils: (energy [J], grads (s, 11), hessians (s, 11, 11)).

    X: (N, 3) positions [m]; theta: (m,) edge twist angles [rad]; triplets: (s, 3) node
    indices; edge_pairs: (s, 2) indices of edges triplet[0] -> triplet[1] and
    triplet[1] -> triplet[2]; A1, A2: (m, 3) reference frames on the current tangents;
    voronoi: (s,) rest Voronoi lengths [m]; EI1, EI2: float or (s,) [N m^2]; kappa_bar: (s, 2)
    rest material curvatures. Row k is ordered [x_a, theta_i, x_b, theta_j, x_c] with
    (a, b, c) = triplets[k], (i, j) = edge_pairs[k]. With want_hessian False, hessians has
    shape (0, 11, 11).
    """
    s = triplets.shape[0]
    grads = np.empty((s, 11))
    hessians = np.empty((s if want_hessian else 0, 11, 11))
    gy, Hy, gk, gD, J = _scratch()
    energy = 0.0
    for k in range(s):
        p, q, r = triplets[k, 0], triplets[k, 1], triplets[k, 2]
        i, j = edge_pairs[k, 0], edge_pairs[k, 1]
        energy += _material_bend_local(
            edge_vector(X, p, q),
            edge_vector(X, q, r),
            theta[i],
            theta[j],
            vec(A1[i]),
            vec(A2[i]),
            vec(A1[j]),
            vec(A2[j]),
            voronoi[k],
            per_stencil(EI1, k),
            per_stencil(EI2, k),
            kappa_bar[k, 0],
            kappa_bar[k, 1],
            want_hessian,
            gy,
            Hy,
            gk,
            gD,
            J,
        )
        if want_hessian:
            stencil_from_edges(gy, Hy, grads[k], hessians[k], True)
        else:
            stencil_from_edges(gy, Hy, grads[k], Hy, False)
    return energy, grads, hessians

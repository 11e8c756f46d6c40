"""Twisting energy of discrete elastic rods (paper eqs. 11-12).

At an interior node with edges e0 = x1 - x0, e1 = x2 - x1, twist angles theta0, theta1 [rad]
and reference twist m [rad] (see :mod:`gridshell.mechanics.energies.frames`):

    tau = theta1 - theta0 + m,   E = 1/2 GJ (tau - tau_bar)^2 / lv

with GJ the torsional stiffness [N m^2] and lv the rest Voronoi length [m]. Energy in J.

Differentiation convention: the reference frames at a perturbed configuration are the
time-parallel transports of the current ones and m is continued from its current value. The
frame of edge j then turns about its tangent by the holonomy of the geodesic loop
t0 -> t1 -> T1 -> T0 on the unit sphere, so exactly

    m(T0, T1) = m + Omega(t0, t1, T1) + Omega(t0, T1, T0),
    Omega(a, b, c) = 2 atan2(a.(b x c), 1 + a.b + b.c + c.a)   (signed spherical area).

Differentiating this at T = t gives, with kb = 2 t0 x t1 / chi, chi = 1 + t0.t1, l_j = |e_j|,
u_j = t_j + (t0 + t1)/chi,

    dm/de_j      = kb / (2 l_j)
    d2m/de_j2    = -(kb u_j^T + u_j kb^T) / (4 l_j^2)
    d2m/de0 de1  = (2 [t0]x - kb (t0 + t1)^T) / (2 chi l0 l1)

These are the formulas of the Jawed et al. (2018) primer; derived from the holonomy they are
seen to be exact for this convention, so the Hessian below is the exact Hessian of E. chi is
floored with the same hairpin floor as kb.
Element DOFs: [x0 (3), theta0, x1 (3), theta1, x2 (3)]. GJ of the batched kernel may be a
float (uniform rod) or an (s,) array (one value per stencil).
"""

import numpy as np
from numba import njit

from gridshell.mechanics.energies.frames import (
    HAIRPIN_FLOOR,
    LENGTH_FLOOR,
    add_skew,
    combo,
    cross,
    dot,
    edge_vector,
    per_stencil,
    scaled,
    stencil_from_edges,
    unit,
)


@njit(cache=True)
def _twist_local(
    e0, e1, theta0, theta1, ref_twist, voronoi_length, GJ, twist_bar, want_hessian, gy, Hy, gm
):
    """Energy [J]; writes gy (8,) and, if asked, Hy (8, 8) in y = [e0, theta0, e1, theta1].

    gm (8,) is scratch (it receives the gradient of the twist tau).
    """
    t0, l0 = unit(e0)
    t1, l1 = unit(e1)
    l0 = max(l0, LENGTH_FLOOR)
    l1 = max(l1, LENGTH_FLOOR)
    chi = max(1.0 + dot(t0, t1), HAIRPIN_FLOOR)
    kb = scaled(2.0 / chi, cross(t0, t1))
    tau = theta1 - theta0 + ref_twist - twist_bar
    stiffness = GJ / voronoi_length
    energy = 0.5 * stiffness * tau * tau
    for i in range(3):
        gm[i] = kb[i] / (2.0 * l0)
        gm[4 + i] = kb[i] / (2.0 * l1)
    gm[3] = -1.0
    gm[7] = 1.0
    for a in range(8):
        gy[a] = stiffness * tau * gm[a]
    if not want_hessian:
        return energy

    for a in range(8):
        for b in range(8):
            Hy[a, b] = stiffness * gm[a] * gm[b]
    w = stiffness * tau
    s = combo(1.0 / chi, t0, 1.0 / chi, t1)
    u0 = combo(1.0, t0, 1.0, s)
    u1 = combo(1.0, t1, 1.0, s)
    c00 = -w / (4.0 * l0 * l0)
    c11 = -w / (4.0 * l1 * l1)
    c01 = w / (2.0 * chi * l0 * l1)
    for i in range(3):
        for j in range(3):
            Hy[i, j] += c00 * (kb[i] * u0[j] + u0[i] * kb[j])
            Hy[4 + i, 4 + j] += c11 * (kb[i] * u1[j] + u1[i] * kb[j])
            h01 = -c01 * kb[i] * s[j] * chi
            Hy[i, 4 + j] += h01
            Hy[4 + j, i] += h01
    add_skew(Hy, 0, 4, 2.0 * c01, t0)
    add_skew(Hy, 4, 0, -2.0 * c01, t0)
    return energy


@njit(cache=True)
def twist_element(x0, x1, x2, theta0, theta1, ref_twist, voronoi_length, GJ, twist_bar):
    """Twisting energy [J], gradient (11,) and Hessian (11, 11) at node x1.

    x0, x1, x2: (3,) positions [m]; theta0, theta1: twist angles [rad] of edges x0->x1 and
    x1->x2; ref_twist: reference twist [rad] on the current frames; voronoi_length: rest
    Voronoi length [m]; GJ: torsional stiffness [N m^2]; twist_bar: rest twist [rad].
    """
    gy, Hy, gm = np.empty(8), np.empty((8, 8)), np.empty(8)
    energy = _twist_local(
        combo(1.0, x1, -1.0, x0),
        combo(1.0, x2, -1.0, x1),
        theta0,
        theta1,
        ref_twist,
        voronoi_length,
        GJ,
        twist_bar,
        True,
        gy,
        Hy,
        gm,
    )
    g = np.empty(11)
    H = np.empty((11, 11))
    stencil_from_edges(gy, Hy, g, H, True)
    return energy, g, H


@njit(cache=True)
def twist_batch(X, theta, triplets, edge_pairs, ref_twist, voronoi, GJ, twist_bar, want_hessian):
    """Twisting of all stencils: (energy [J], grads (s, 11), hessians (s, 11, 11)).

    X: (N, 3) positions [m]; theta: (m,) edge twist angles [rad]; triplets: (s, 3) node
    indices; edge_pairs: (s, 2) indices of edges triplet[0] -> triplet[1] and
    triplet[1] -> triplet[2]; ref_twist: (s,) reference twists [rad] on the current frames;
    voronoi: (s,) rest Voronoi lengths [m]; GJ: float or (s,) [N m^2]; twist_bar: (s,) rest
    twists [rad]. Row k is ordered [x_a, theta_i, x_b, theta_j, x_c] as in
    :func:`gridshell.mechanics.energies.material_bending.material_bend_batch`. With want_hessian
    False, hessians has shape (0, 11, 11).
    """
    s = triplets.shape[0]
    grads = np.empty((s, 11))
    hessians = np.empty((s if want_hessian else 0, 11, 11))
    gy, Hy, gm = np.empty(8), np.empty((8, 8)), np.empty(8)
    energy = 0.0
    for k in range(s):
        p, q, r = triplets[k, 0], triplets[k, 1], triplets[k, 2]
        i, j = edge_pairs[k, 0], edge_pairs[k, 1]
        energy += _twist_local(
            edge_vector(X, p, q),
            edge_vector(X, q, r),
            theta[i],
            theta[j],
            ref_twist[k],
            voronoi[k],
            per_stencil(GJ, k),
            twist_bar[k],
            want_hessian,
            gy,
            Hy,
            gm,
        )
        if want_hessian:
            stencil_from_edges(gy, Hy, grads[k], hessians[k], True)
        else:
            stencil_from_edges(gy, Hy, grads[k], Hy, False)
    return energy, grads, hessians

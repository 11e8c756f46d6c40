"""Frames and discrete kinematics of discrete elastic rods (Bergou 2008/2010; Jawed et al. 2018).

Every edge carries an orthonormal, right-handed reference frame (a1, a2, t) with a2 = t x a1
and a twist angle theta [rad]; the material frame is

    m1 = cos(theta) a1 + sin(theta) a2,   m2 = -sin(theta) a1 + cos(theta) a2.

Reference frames are carried from one time step to the next by *time-parallel transport*
(the minimal rotation taking the old unit tangent to the new one). The *reference twist* of an
interior node is the signed angle, about t^i, from the space-parallel-transported a1^{i-1} to
a1^i; it is updated incrementally so it never jumps by 2 pi.

The stencil of an interior node is ordered [x0 (3), theta0, x1 (3), theta1, x2 (3)] (11 DOFs)
with edges e0 = x1 - x0, e1 = x2 - x1. The energies are differentiated in the edge variables
y = [e0 (3), theta0, e1 (3), theta1] (8) and mapped to the stencil by :func:`stencil_from_edges`.

Guards. The curvature-binormal denominator D = |e0||e1| + e0.e1 = |e0||e1| (1 + cos phi) is
floored at ``HAIRPIN_FLOOR * |e0||e1|`` (reached at phi = pi - 1.4e-3 rad): kappa_b stays finite
(at most 2 sin(phi)/HAIRPIN_FLOOR) and vanishes exactly at a hairpin, so no NaN can appear.
Transport between exactly antiparallel tangents rotates by pi about a deterministic axis.

Units: positions and lengths in m, angles in rad, kappa_b dimensionless (2 tan(phi/2)).

The energy kernels call the njit helpers of this module. numba's on-disk cache of a caller
does not notice edits made here, so clear ``__pycache__`` after editing this file. The module is
a little longer than 400 lines because the frame kinematics and their first and second
derivatives belong together: they are checked against each other by finite differences.
"""

import numpy as np
from numba import njit, types
from numba.extending import overload

HAIRPIN_FLOOR = 1e-6
"""Floor of 1 + cos(phi) in the curvature-binormal denominator."""

ANTIPARALLEL_TOL = 1e-6
"""Below this value of 1 + t1.t2 transport goes through the geodesic midpoint."""

AXIS_TOL = 1e-14
"""Below this |t1 + t2| the tangents count as exactly antiparallel."""

LENGTH_FLOOR = 1e-300
"""Floor of edge lengths [m] when forming unit tangents (only prevents division by zero)."""


# 3-vector helpers. They accept arrays or tuples and return tuples, which live on the stack:
# the per-stencil kernels stay free of heap allocations.
@njit(cache=True)
def vec(a):
    """The 3-vector a as a tuple."""
    return (a[0], a[1], a[2])


@njit(cache=True)
def cross(a, b):
    """Cross product a x b."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True)
def dot(a, b):
    """Dot product a . b."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True)
def combo(s, a, r, b):
    """Linear combination s a + r b."""
    return (s * a[0] + r * b[0], s * a[1] + r * b[1], s * a[2] + r * b[2])


@njit(cache=True)
def scaled(s, a):
    """s a."""
    return (s * a[0], s * a[1], s * a[2])


@njit(cache=True)
def unit(v):
    """(v / |v|, |v|); |v| is floored at ``LENGTH_FLOOR`` for the division only."""
    length = np.sqrt(dot(v, v))
    return scaled(1.0 / max(length, LENGTH_FLOOR), v), length


@njit(cache=True)
def _perpendicular(t):
    """Tuple form of :func:`perpendicular_unit`."""
    k = 0
    for i in range(1, 3):
        if abs(t[i]) < abs(t[k]):
            k = i
    axis = (1.0 if k == 0 else 0.0, 1.0 if k == 1 else 0.0, 1.0 if k == 2 else 0.0)
    return unit(combo(1.0, axis, -t[k], t))[0]


@njit(cache=True)
def perpendicular_unit(t):
    """A unit vector (3,) perpendicular to the unit vector t, chosen deterministically.

    The global axis least aligned with t (first one on ties) is projected onto the plane of t.
    """
    return np.array(_perpendicular(t))


@njit(cache=True)
def _rotate_onto(v, t1, t2):
    """Minimal rotation of v taking t1 to t2: R v = c v + w x v + (w.v) w / (1 + c).

    c = t1.t2, w = t1 x t2; no 0/0 for nearly parallel tangents, identity for t1 = t2;
    accurate while 1 + c is not tiny.
    """
    w = cross(t1, t2)
    c = dot(t1, t2)
    wv = cross(w, v)
    f = dot(w, v) / (1.0 + c)
    return (c * v[0] + wv[0] + f * w[0], c * v[1] + wv[1] + f * w[1], c * v[2] + wv[2] + f * w[2])


@njit(cache=True)
def transport(v, t1, t2):
    """Tuple form of :func:`parallel_transport`."""
    if 1.0 + dot(t1, t2) > ANTIPARALLEL_TOL:
        return _rotate_onto(v, t1, t2)
    mid, length = unit(combo(1.0, t1, 1.0, t2))
    if length < AXIS_TOL:
        mid = _perpendicular(t1)
    return _rotate_onto(_rotate_onto(v, t1, mid), mid, t2)


@njit(cache=True)
def parallel_transport(v, t1, t2):
    """Rotate v (3,) by the minimal rotation (about t1 x t2) taking unit t1 to unit t2.

    Near antiparallel tangents the axis t1 x t2 is ill-conditioned, so the rotation is split
    at the geodesic midpoint m = (t1 + t2)/|t1 + t2| (accurate, as t1 + t2 cancels exactly
    there) into two well-conditioned rotations t1 -> m -> t2 about the same axis. For exactly
    antiparallel tangents m is :func:`perpendicular_unit` (t1), i.e. a rotation by pi about a
    deterministic axis.
    """
    return np.array(transport(v, t1, t2))


@njit(cache=True)
def signed_angle(u, v, n):
    """Angle [rad] in (-pi, pi] rotating u onto v about the unit axis n (u, v normal to n)."""
    return np.arctan2(dot(cross(u, v), n), dot(u, v))


@njit(cache=True)
def wrap_to_pi(angle):
    """angle [rad] shifted by a multiple of 2 pi into [-pi, pi)."""
    return angle - 2.0 * np.pi * np.floor((angle + np.pi) / (2.0 * np.pi))


@njit(cache=True)
def _put(out, k, v):
    """out[k, :] = v for a 3-vector v."""
    out[k, 0] = v[0]
    out[k, 1] = v[1]
    out[k, 2] = v[2]


@njit(cache=True)
def edge_vector(X, i, j):
    """X[j] - X[i] as a tuple [m]."""
    return (X[j, 0] - X[i, 0], X[j, 1] - X[i, 1], X[j, 2] - X[i, 2])


@njit(cache=True)
def edge_tangents(X, edges):
    """Unit tangents (m, 3) of the edges (m, 2) [node indices, oriented 0 -> 1] of X (N, 3) [m]."""
    m = edges.shape[0]
    T = np.empty((m, 3))
    for k in range(m):
        _put(T, k, unit(edge_vector(X, edges[k, 0], edges[k, 1]))[0])
    return T


@njit(cache=True)
def transport_frames(A1, A2, T_old, T_new):
    """Time-parallel transport of reference frames (A1, A2) (m, 3) from T_old to T_new (m, 3).

    Used once per step (or per Newton iterate) to carry the frames of the last converged step
    onto the current tangents. Returns new arrays (A1, A2); orthonormality is preserved.
    """
    m = A1.shape[0]
    B1 = np.empty((m, 3))
    B2 = np.empty((m, 3))
    for k in range(m):
        _put(B1, k, transport(A1[k], T_old[k], T_new[k]))
        _put(B2, k, transport(A2[k], T_old[k], T_new[k]))
    return B1, B2


@njit(cache=True)
def material_frames(A1, A2, theta):
    """Material directors (M1, M2) (m, 3) from reference frames (m, 3) and twist angles (m,).

    theta in rad; m1 = cos(theta) a1 + sin(theta) a2, m2 = -sin(theta) a1 + cos(theta) a2.
    """
    c = np.cos(theta).reshape(-1, 1)
    s = np.sin(theta).reshape(-1, 1)
    return c * A1 + s * A2, c * A2 - s * A1


@njit(cache=True)
def reference_twist_increment(a1_prev, t_prev, a1, t, ref_twist_old):
    """Reference twist [rad] at one node, continued from ``ref_twist_old`` without 2 pi jumps.

    The raw twist is the signed angle about t from a1_prev space-parallel-transported from
    t_prev to t, to a1; the result is the representative of it closest to ref_twist_old.
    """
    raw = signed_angle(transport(a1_prev, t_prev, t), a1, t)
    return ref_twist_old + wrap_to_pi(raw - ref_twist_old)


@njit(cache=True)
def reference_twist(A1, T, edge_pairs, ref_twist_old):
    """Reference twists (s,) [rad] of all stencils, updated incrementally from ref_twist_old (s,).

    A1, T: (m, 3) reference directors and unit tangents of the edges (frames already
    time-transported onto T); edge_pairs: (s, 2) edge indices (i - 1, i) of each stencil.
    """
    s = edge_pairs.shape[0]
    out = np.empty(s)
    for k in range(s):
        i, j = edge_pairs[k, 0], edge_pairs[k, 1]
        out[k] = reference_twist_increment(A1[i], T[i], A1[j], T[j], ref_twist_old[k])
    return out


@njit(cache=True)
def initial_frames(X, edges, edge_pairs, up):
    """Space-parallel reference frames (A1, A2) (m, 3) for rods given by edges and edge_pairs.

    X: (N, 3) positions [m]; edges: (m, 2) node indices oriented along each rod; edge_pairs:
    (s, 2) consecutive edges (i - 1, i) along a rod; up: (3,) preferred direction of a1 on the
    first edge of each rod (projected perpendicular to its tangent; a deterministic
    perpendicular is used when up is parallel to it). Each following edge gets the frame of its
    predecessor space-parallel-transported onto its tangent, so every reference twist is zero
    (to round-off), except at the closing pair of a closed loop of edges.
    """
    m = edges.shape[0]
    T = edge_tangents(X, edges)
    has_pred = np.zeros(m, dtype=np.bool_)
    succ = np.full(m, -1, dtype=np.int64)
    for k in range(edge_pairs.shape[0]):
        has_pred[edge_pairs[k, 1]] = True
        succ[edge_pairs[k, 0]] = edge_pairs[k, 1]
    A1 = np.empty((m, 3))
    A2 = np.empty((m, 3))
    done = np.zeros(m, dtype=np.bool_)
    up_length = np.sqrt(dot(up, up))
    for sweep in range(2):  # rod starts first, then closed loops from an arbitrary edge
        for root in range(m):
            if done[root] or (sweep == 0 and has_pred[root]):
                continue
            p, length = unit(combo(1.0, up, -dot(up, T[root]), T[root]))
            _put(A1, root, p if length > 1e-12 * up_length else _perpendicular(T[root]))
            _put(A2, root, cross(T[root], A1[root]))
            done[root] = True
            prev, k = root, succ[root]
            while k >= 0 and not done[k]:
                _put(A1, k, transport(A1[prev], T[prev], T[k]))
                _put(A2, k, cross(T[k], A1[k]))
                done[k] = True
                prev, k = k, succ[k]
    return A1, A2


@njit(cache=True)
def curvature_binormal(e0, e1):
    """kappa_b (3,) = 2 (e0 x e1) / (|e0||e1| + e0.e1) (dimensionless), hairpin-guarded."""
    l0 = np.sqrt(dot(e0, e0))
    l1 = np.sqrt(dot(e1, e1))
    denominator = max(l0 * l1 + dot(e0, e1), HAIRPIN_FLOOR * l0 * l1)
    return np.array(scaled(2.0 / max(denominator, LENGTH_FLOOR), cross(e0, e1)))


@njit(cache=True)
def binormal_kinematics(e0, e1, t0, t1, l0, l1, gD, J):
    """kappa_b and its derivatives w.r.t. [e0, e1]; t_j = e_j / l_j are the unit tangents.

    Returns (kb, n, D, alpha, beta) with n = e0 x e1 and D = alpha l0 l1 + beta e0.e1, where
    (alpha, beta) = (1, 1), or (HAIRPIN_FLOOR, 0) when the hairpin floor is active. Writes the
    gradient of D into gD (6,) and the Jacobian of kappa_b into J (3, 6).
    """
    n = cross(e0, e1)
    D = l0 * l1 + dot(e0, e1)
    alpha, beta = 1.0, 1.0
    if HAIRPIN_FLOOR * l0 * l1 > D:
        alpha, beta = HAIRPIN_FLOOR, 0.0
        D = HAIRPIN_FLOOR * l0 * l1
    for i in range(3):
        gD[i] = alpha * l1 * t0[i] + beta * e1[i]
        gD[3 + i] = alpha * l0 * t1[i] + beta * e0[i]
    # J = 2 dn/de / D - 2 n gD^T / D^2 with dn/de0 = -[e1]x, dn/de1 = [e0]x
    for i in range(3):
        for j in range(6):
            J[i, j] = -2.0 * n[i] * gD[j] / (D * D)
    add_skew(J, 0, 0, -2.0 / D, e1)
    add_skew(J, 0, 3, 2.0 / D, e0)
    return scaled(2.0 / D, n), n, D, alpha, beta


@njit(cache=True)
def add_binormal_hessian_dot(Hy, c, e0, e1, t0, t1, l0, l1, n, D, gD, alpha, beta):
    """Add the Hessian of c . kappa_b w.r.t. [e0, e1] (c fixed) to the e-blocks of Hy (8, 8).

    c.kappa_b = 2 (c.n) / D with n = e0 x e1 bilinear (d2(c.n)/de0 de1 = -[c]x) and
    d2D/de0^2 = alpha (l1/l0)(I - t0 t0^T), d2D/de1^2 = alpha (l0/l1)(I - t1 t1^T),
    d2D/de0 de1 = alpha t0 t1^T + beta I. Hy is laid out as y = [e0, theta0, e1, theta1].
    """
    gcn0 = cross(e1, c)  # gradient of c.n w.r.t. e0
    gcn1 = cross(c, e0)  # ... and e1
    cn = dot(c, n)
    inv_d2 = 1.0 / (D * D)
    r00 = alpha * l1 / l0
    r11 = alpha * l0 / l1
    for i in range(6):
        yi = i + i // 3
        gi = gcn0[i] if i < 3 else gcn1[i - 3]
        for j in range(6):
            a, b = i % 3, j % 3
            gj = gcn0[j] if j < 3 else gcn1[j - 3]
            d = 1.0 if a == b else 0.0
            if i < 3 and j < 3:
                hd = r00 * (d - t0[a] * t0[b])
            elif i >= 3 and j >= 3:
                hd = r11 * (d - t1[a] * t1[b])
            elif i < 3:
                hd = alpha * t0[a] * t1[b] + beta * d
            else:
                hd = alpha * t0[b] * t1[a] + beta * d
            Hy[yi, j + j // 3] += inv_d2 * (
                -2.0 * (gi * gD[j] + gD[i] * gj) - 2.0 * cn * hd + 4.0 * cn * gD[i] * gD[j] / D
            )
    add_skew(Hy, 0, 4, -2.0 / D, c)
    add_skew(Hy, 4, 0, 2.0 / D, c)


def per_stencil(value, k):
    """value[k] for an array, value itself for a scalar (resolved at compile time)."""
    return value[k] if np.ndim(value) else value


@overload(per_stencil)
def _per_stencil_overload(value, k):
    if isinstance(value, types.Array):
        return lambda value, k: value[k]
    return lambda value, k: value


@njit(cache=True)
def add_skew(M, r, col, scale, v):
    """M[r:r+3, col:col+3] += scale * [v]x, with [v]x u = v x u."""
    M[r, col + 1] -= scale * v[2]
    M[r, col + 2] += scale * v[1]
    M[r + 1, col] += scale * v[2]
    M[r + 1, col + 2] -= scale * v[0]
    M[r + 2, col] -= scale * v[1]
    M[r + 2, col + 1] += scale * v[0]


@njit(cache=True)
def stencil_from_edges(gy, Hy, g, H, want_hessian):
    """Map gradient gy (8,) / Hessian Hy (8, 8) in edge variables to the 11-DOF stencil.

    Writes g (11,) and, if want_hessian, H (11, 11), ordered [x0, theta0, x1, theta1, x2];
    the chain rule uses e0 = x1 - x0, e1 = x2 - x1. H is exactly symmetric.
    """
    for i in range(3):
        g[i] = -gy[i]
        g[4 + i] = gy[i] - gy[4 + i]
        g[8 + i] = gy[4 + i]
    g[3] = gy[3]
    g[7] = gy[7]
    if not want_hessian:
        return
    for i in range(3):
        for j in range(3):
            e00 = Hy[i, j]
            e01 = Hy[i, 4 + j]
            e10 = Hy[4 + i, j]
            e11 = Hy[4 + i, 4 + j]
            H[i, j] = e00
            H[i, 4 + j] = e01 - e00
            H[i, 8 + j] = -e01
            H[4 + i, 4 + j] = e00 - e01 - e10 + e11
            H[4 + i, 8 + j] = e01 - e11
            H[8 + i, 8 + j] = e11
        for t in (3, 7):  # theta rows
            H[t, i] = -Hy[t, i]
            H[t, 4 + i] = Hy[t, i] - Hy[t, 4 + i]
            H[t, 8 + i] = Hy[t, 4 + i]
    H[3, 3] = Hy[3, 3]
    H[3, 7] = Hy[3, 7]
    H[7, 7] = Hy[7, 7]
    for a in range(11):  # complete by symmetry from the entries filled above
        for b in range(a + 1, 11):
            if (b == 3 or b == 7) and a != 3:
                H[a, b] = H[b, a]  # x row above a theta row: filled as theta row b
            else:
                H[b, a] = H[a, b]

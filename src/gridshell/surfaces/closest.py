"""Closest points on target patches: graphs z = f(x, y) >= 0 over an ellipse.

A patch is the graph over the closed domain x²/a² + y²/b² <= 1; its rim is
the boundary ellipse at z = 0.  The hemisphere and the semi-ellipsoid have
exact projections; any other graph is handled by :class:`ChartProjector`,
whose local minimum is compared with the rim.  The fitness needs these
distances for every rod node, so everything is vectorised over points
(N, 3).  Lengths are in metres.
"""

from __future__ import annotations

import math

import numpy as np
import sympy
from numba import njit
from scipy.spatial import cKDTree

from gridshell.surfaces.chart_newton import RIM_BAND, chart_newton, scalar_source
from gridshell.surfaces.formula import HeightFormula, X, Y, lambdify_stack

_SEED_GRID = 61  # seed sample for closest points: grid points per axis
# A point whose height above or below the surface is at most this over the largest principal
# curvature is seeded from the surface point straight below or above it (half the smallest
# radius of curvature: its closest point is then within one radius of that point)
_NEAR_CURVATURE = 0.5
_BISECTIONS = 100
_SECULAR_NEWTON_STEPS = 30
_ROUND_OFF = 2.0**-50  # relative step below which a Newton iterate has settled


def _sq_ratio(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    """(num/den)², with 0 wherever num == 0 (also when den == 0)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(num == 0, 0.0, (num / den) ** 2)


def _bisect(g, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Vectorised bisection for the change of g from > 0 at lo to <= 0 at hi.

    Uses geometric midpoints once lo > 0, so roots near zero are found to full
    relative precision.
    """
    lo, hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
    for _ in range(_BISECTIONS):
        if np.all(hi - lo <= 1e-15 * hi):
            break
        mid = np.where(lo > 0, np.sqrt(lo) * np.sqrt(hi), 0.5 * (lo + hi))
        positive = g(mid) > 0
        lo = np.where(positive, mid, lo)
        hi = np.where(positive, hi, mid)
    return 0.5 * (lo + hi)


def _secular_root(w: np.ndarray, shift: np.ndarray, lo: np.ndarray, hi: np.ndarray):
    """Root s in [lo, hi] of S(s) = Σ (w_i / (s + shift_i))² = 1 per row (w >= 0, S(lo) >= 1).

    Newton on h(s) = S(s)^(-1/2) - 1 = (Σ u_i^-2)^(-1/2) - 1 with u_i = (s + shift_i) / w_i
    affine in s: increasing, concave (that norm-like function is concave in u > 0) and nearly
    linear, so from lo, where h <= 0, the iterates rise monotonically onto the root without
    passing it, in a few steps; a row stops once its step is below round-off. Rows still
    moving after ``_SECULAR_NEWTON_STEPS`` are finished by bisection.
    """
    s = np.array(lo, dtype=float)
    todo = np.flatnonzero(s < hi)
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(_SECULAR_NEWTON_STEPS):
            gap = s[todo, None] + shift
            ratio = np.where(w[todo] == 0, 0.0, w[todo] / gap)
            total = np.sum(ratio**2, axis=1)
            slope = -2.0 * np.sum(np.where(ratio == 0, 0.0, ratio**2 / gap), axis=1)
            step = 2.0 * total * (1.0 - np.sqrt(total)) / slope
            if not np.all(np.isfinite(step)):
                break  # not expected for S(lo) >= 1; bisection is safe for any row
            moved = step > _ROUND_OFF * s[todo]
            s[todo] = np.where(moved, np.minimum(s[todo] + step, hi[todo]), s[todo])
            todo = todo[moved & (s[todo] < hi[todo])]
            if todo.size == 0:
                return s
    w_left = w[todo]
    s[todo] = _bisect(
        lambda x: np.sum(_sq_ratio(w_left, x[:, None] + shift), axis=1) - 1.0, s[todo], hi[todo]
    )
    return s


def _project_to_ellipsoid(points: np.ndarray, axes) -> np.ndarray:
    """Closest points on the ellipsoid Σ (q_i/e_i)² = 1 (any dimension), exact.

    Eberly's method: q_i = e_i² p_i / (t + e_i²) with t the largest root of
    Σ (e_i p_i / (t + e_i²))² = 1; written with s = t + min(e)² >= 0 and
    solved by :func:`_secular_root`.  The degenerate case (zero components along
    the smallest axis, point inside the central section) is handled explicitly.
    """
    e = np.asarray(axes, dtype=float)
    y = np.abs(points)
    w = e * y
    shift = e**2 - e.min() ** 2
    pole = shift == 0
    fixed = np.where(pole, 0.0, e**2 * y / np.where(pole, 1.0, shift))
    rest = 1.0 - np.sum((fixed / e) ** 2, axis=1)
    degenerate = np.all(~pole | (y == 0), axis=1) & (rest >= 0)
    lo = np.maximum(np.max(w - shift, axis=1), 0.0)
    # S(|w|) <= 1: the root lies in [lo, |w|] (|w| >= lo, but may underflow to 0)
    hi = np.where(degenerate, 0.0, np.maximum(np.linalg.norm(w, axis=1), lo))
    s = _secular_root(w, shift, np.minimum(lo, hi), hi)
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.where(w == 0, 0.0, e**2 * y / (s[:, None] + shift))
    k = int(np.argmin(e))
    fixed[:, k] = e[k] * np.sqrt(np.maximum(rest, 0.0))
    q = np.where(degenerate[:, None], fixed, q)
    return np.where(points < 0, -q, q)


def _upper_critical_points(p: np.ndarray, axes) -> list[np.ndarray]:
    """Candidate closest points on the upper half-ellipsoid for points with z < 0.

    An interior local minimum of the distance needs a Lagrange multiplier t
    with -min(a, b)² <= t < -c² (second-order condition), which exists only
    when c < min(a, b).  With s = -(t + c²) in (0, L), L = min(a, b)² - c²,
    the constraint function G(s) is convex and has zero or two roots; both
    are returned (rows of NaN where absent or off the surface).
    """
    a, b, c = axes
    L = min(a, b) ** 2 - c**2
    if L <= 0:
        return []
    d = np.array([a**2 - c**2, b**2 - c**2])
    w = np.array([a, b]) * np.abs(p[:, :2])
    wz = c * np.abs(p[:, 2])

    def G(s):
        return np.sum(_sq_ratio(w, d - s[:, None]), axis=1) + (wz / s) ** 2 - 1.0

    def minus_dG(s):
        with np.errstate(divide="ignore", invalid="ignore"):
            slope = np.where(w == 0, 0.0, w**2 / (d - s[:, None]) ** 3)
        return wz**2 / s**3 - np.sum(slope, axis=1)

    zeros, ends = np.zeros(len(p)), np.full(len(p), L)
    s_min = _bisect(minus_dG, zeros, ends)
    has_roots = G(s_min) < 0
    roots = (
        _bisect(G, np.minimum(wz, s_min), s_min),
        _bisect(lambda s: -G(s), s_min, ends),
    )
    candidates = []
    for s in roots:
        with np.errstate(divide="ignore", invalid="ignore"):
            q_xy = np.array([a, b]) ** 2 * p[:, :2] / (d - s[:, None])
            q = np.column_stack([q_xy, c**2 * np.abs(p[:, 2]) / s])
        on_surface = np.abs(np.sum((q / np.array(axes)) ** 2, axis=1) - 1.0) < 1e-9
        candidates.append(np.where((has_roots & on_surface)[:, None], q, np.nan))
    return candidates


def closest_on_rim(p: np.ndarray, rim: tuple[float, float]) -> np.ndarray:
    """Closest points (N, 3) on the boundary ellipse with semi-axes ``rim`` (m) at z = 0: the
    radial projection on a circle (the centre goes to (a, 0)), else the ellipse projection."""
    a, b = rim
    if a == b:
        return _closest_on_circle(np.ascontiguousarray(p, dtype=float), float(a))
    q = _project_to_ellipsoid(p[:, :2], rim)
    return np.column_stack([q, np.zeros(len(p))])


@njit(cache=True)
def _closest_on_circle(p, radius):
    """Radial projection (N, 3) of points p onto the circle of ``radius`` (m) at z = 0; the
    centre (or a NaN point) goes to (radius, 0, 0)."""
    out = np.zeros((p.shape[0], 3))
    for i in range(p.shape[0]):
        rho = math.hypot(p[i, 0], p[i, 1])
        if rho > 0:
            out[i, 0] = radius * p[i, 0] / rho
            out[i, 1] = radius * p[i, 1] / rho
        else:
            out[i, 0] = radius
    return out


@njit(cache=True)
def distances(p, q):
    """|p - q| per row (N,) of two point sets (N, 3), m (summed x, y, z, as numpy's norm)."""
    out = np.empty(p.shape[0])
    for i in range(p.shape[0]):
        dx, dy, dz = p[i, 0] - q[i, 0], p[i, 1] - q[i, 1], p[i, 2] - q[i, 2]
        out[i] = math.sqrt(dx * dx + dy * dy + dz * dz)
    return out


@njit(cache=True)
def nearer_of(p, first, to_first, second):
    """Per row the nearer to p of two candidate points (N, 3) and its distance, ``to_first``
    the distances of ``first``: ``first`` where strictly nearer or where ``second`` is NaN."""
    to_second = distances(p, second)
    points = np.empty_like(first)
    out = np.empty(p.shape[0])
    for i in range(p.shape[0]):
        if to_first[i] < to_second[i] or to_second[i] != to_second[i]:
            points[i], out[i] = first[i], to_first[i]
        else:
            points[i], out[i] = second[i], to_second[i]
    return points, out


def closest_on_hemisphere(p: np.ndarray, radius: float, rim: tuple[float, float]) -> np.ndarray:
    """Closest points (N, 3) on the hemisphere of ``radius`` (m) standing on ``rim``.

    Radial projection above ground; points below ground are nearest to the rim.
    """
    norm = np.linalg.norm(p, axis=1)[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.where(norm > 0, radius * p / norm, np.array([0.0, 0.0, radius]))
    below = p[:, 2] < 0
    q[below] = closest_on_rim(p[below], rim)
    return q


def closest_on_semi_ellipsoid(p: np.ndarray, axes, rim: tuple[float, float]) -> np.ndarray:
    """Closest points (N, 3) on the upper half of the ellipsoid ``axes`` (m) on ``rim``.

    Exact ellipsoid projection; below ground the nearest of the rim and the
    exact critical points of the upper half.
    """
    q = _project_to_ellipsoid(p, axes)
    below = p[:, 2] < 0
    if below.any():
        pb = p[below]
        best = closest_on_rim(pb, rim)
        for candidate in _upper_critical_points(pb, axes):
            best = nearer_of(pb, candidate, distances(pb, candidate), best)[0]
        q[below] = best
    return q


class ChartProjector:
    """Closest points on a graph z = f(x, y) over the ellipse x²/a² + y²/b² <= 1.

    Works in the chart x = a ξ √(2 − σ), y = b η √(2 − σ), σ = ξ² + η² <= 1,
    which maps the unit disk onto the ellipse with 1 − x²/a² − y²/b² = (1 − σ)²:
    caps with vertical tangents at the rim (f ~ √(1 − x²/a² − y²/b²)) become
    smooth in (ξ, η), and the centre is regular.  A point p near the surface
    (height above or below it at most ``_NEAR_CURVATURE`` over the largest
    principal curvature seen on a dense surface sample) is seeded near the
    surface point straight above or below it (corrected along its tangent
    plane): its closest point lies within twice that height, one radius of
    curvature, where Newton converges to it.  Other points are seeded
    from the nearest sample point (KD-tree), which keeps the basin of the
    nearest part of the surface.  Seeds are refined by damped Newton
    (Gauss-Newton where the Hessian is not positive definite); iterates stay
    strictly inside the disk.  Lengths in m, chart coordinates dimensionless.
    """

    def __init__(self, surface: HeightFormula, a: float, b: float, height):
        xi, eta = sympy.symbols("xi eta", real=True)
        m = sympy.sqrt(2 - xi**2 - eta**2)
        x, y = a * xi * m, b * eta * m
        position = [x, y, surface.expr.subs({X: x, Y: y}, simultaneous=True)]
        first = [sympy.diff(c, var) for var in (xi, eta) for c in position]
        second = [
            sympy.diff(c, v, w) for v, w in ((xi, xi), (xi, eta), (eta, eta)) for c in position
        ]
        self._height, self._a, self._b = height, a, b
        self._slope = surface.f_x, surface.f_y
        self._jet = lambdify_stack(position + first + second, (xi, eta))
        self._newton = chart_newton(
            scalar_source(position, (xi, eta)), scalar_source(position + first + second, (xi, eta))
        )
        g1, g2 = np.meshgrid(*(2 * [np.linspace(-1.0, 1.0, _SEED_GRID)]))
        keep = g1**2 + g2**2 < 1.0  # the rim itself has its own exact candidate
        self._seeds = np.column_stack([g1[keep], g2[keep]])
        jet = self._jet(*self._seeds.T)
        self._tree = cKDTree(jet[0:3].T)
        curvature = np.nanmax(_largest_curvature(jet), initial=0.0)
        self._near = _NEAR_CURVATURE / curvature if curvature > 0 else np.inf  # m

    def _seed(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Chart seeds (ξ, η) of points p (N, 3): where p is near the surface (see the class
        docstring), over p's projection onto the tangent plane of the surface point straight
        below or above it (one Gauss-Newton step from that point, which saves Newton one);
        else the nearest sample point."""
        x, y = p[:, 0], p[:, 1]
        lift = p[:, 2] - self._height(x, y)  # height of p above the surface, m
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            f_x, f_y = (np.broadcast_to(f(x, y), x.shape) for f in self._slope)
            xi, eta = _tangent_seeds(x, y, lift, f_x, f_y, self._a, self._b)
        far = ~(np.abs(lift) <= self._near)
        if far.any():
            xi[far], eta[far] = self._seeds[self._tree.query(p[far])[1]].T
        return xi, eta

    def project(self, p: np.ndarray, settled: np.ndarray | None = None) -> np.ndarray:
        """Local minimiser (N, 3) of |X(ξ, η) − p|² from the seed of each point.

        Rows where ``settled`` is True (points whose closest point is already known, such as
        points on the rim) are not searched and come back NaN. A point stops once its Newton
        step is below ``SETTLED`` (taken in full): Newton converges quadratically there, so
        another step would move it by about the square of that, far below round-off of the
        distance (which is stationary at the minimiser). The iteration is compiled
        (:mod:`gridshell.surfaces.chart_newton`).
        """
        todo = np.arange(len(p)) if settled is None else np.flatnonzero(~settled)
        xi, eta = self._seed(p[todo])
        self._newton(np.ascontiguousarray(p[todo], dtype=float), xi, eta)  # refined in place
        m = np.sqrt(2.0 - xi**2 - eta**2)
        x, y = self._a * xi * m, self._b * eta * m
        out = np.full((len(p), 3), np.nan)
        out[todo] = np.column_stack([x, y, self._height(x, y)])  # no formula work on NaN rows
        return out


@njit(cache=True, error_model="numpy")
def _tangent_seeds(x, y, lift, f_x, f_y, a, b):
    """Chart seeds (ξ, η) of points at (x, y) (m) ``lift`` above the surface with slopes f_x,
    f_y there: the chart point over the foot of one Gauss-Newton step onto the tangent plane
    (over (x, y) itself where that step is not finite: vertical tangents at a cap's rim),
    with σ (2 − σ) = ρ² kept off the rim fold. In the arithmetic order of the numpy
    expression it replaces (NaN-propagating min / max)."""
    xi, eta = np.empty(x.shape[0]), np.empty(x.shape[0])
    for i in range(x.shape[0]):
        fx, fy = f_x[i], f_y[i]
        along = lift[i] / (1.0 + fx * fx + fy * fy)
        dx, dy = along * fx, along * fy
        steep = not (math.isfinite(dx) and math.isfinite(dy))
        u = (x[i] if steep else x[i] + dx) / a
        v = (y[i] if steep else y[i] + dy) / b
        rho = math.hypot(u, v)
        radicand = 1.0 - rho * rho
        radicand = radicand if (radicand >= 0.0 or radicand != radicand) else 0.0
        sigma = 1.0 - math.sqrt(radicand)
        sigma = sigma if (sigma <= 1.0 - RIM_BAND or sigma != sigma) else 1.0 - RIM_BAND
        scale = math.sqrt(sigma) / rho if rho > 0 else 0.0
        xi[i], eta[i] = u * scale, v * scale
    return xi, eta


def _largest_curvature(jet: np.ndarray) -> np.ndarray:
    """Largest absolute principal curvature (1/m) of the surface at chart points from its jet
    (position, first and second derivatives, as ``ChartProjector._jet``): |H| + √(H² − K) from
    the first (E, F, G) and second (L, M, N) fundamental forms."""
    d1, d2 = jet[3:6], jet[6:9]
    normal = np.cross(d1, d2, axis=0)
    normal = normal / np.linalg.norm(normal, axis=0)
    E, F, G = np.sum(d1 * d1, axis=0), np.sum(d1 * d2, axis=0), np.sum(d2 * d2, axis=0)
    L, M, N = (np.sum(normal * jet[k : k + 3], axis=0) for k in (9, 12, 15))
    det = E * G - F**2
    mean = (E * N + G * L - 2.0 * F * M) / (2.0 * det)
    gauss = (L * N - M**2) / det
    return np.abs(mean) + np.sqrt(np.maximum(mean**2 - gauss, 0.0))

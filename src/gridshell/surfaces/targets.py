"""Target surfaces z = f(x, y) over an elliptic final boundary (section 2).

The four surfaces of the paper, eqs. (1)-(4), and user formula targets are
all graphs over the ellipse x²/a² + y²/b² <= 1 that vanish on its rim, where
the rod ends sit on the ground.  A :class:`Target` provides the printed
residual Γ, heights and slopes, the surface area and volume needed by
eqs. (19)-(21), and a vectorised closest-point projection used by the
fitness.  Lengths are in metres, areas in m², volumes in m³.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from functools import cached_property, lru_cache
from importlib import resources

import numpy as np
import sympy
import yaml
from scipy.spatial import cKDTree

from gridshell.surfaces.formula import HeightFormula, X, Y, lambdify_stack, parse_height_formula

PAPER_TARGETS = ("hemisphere", "paraboloid", "gaussian", "semi-ellipsoid")
KINDS = (*PAPER_TARGETS, "formula")

#: Height field of each paper target and the parameters it needs.
_BUILTIN_FORMULAS = {
    "hemisphere": ("sqrt(r_F**2 - x**2 - y**2)", ("r_F",)),
    "paraboloid": ("h_P*(1 - (x**2 + y**2)/r_F**2)", ("r_F", "h_P")),
    "gaussian": (
        "A_G*exp(-(x**2 + y**2)/(2*sigma**2)) - A_G*exp(-r_F**2/(2*sigma**2))",
        ("r_F", "A_G", "sigma"),
    ),
    "semi-ellipsoid": ("c_E*sqrt(1 - x**2/a_E**2 - y**2/b_E**2)", ("a_E", "b_E", "c_E")),
}

_N_PHI = 128  # Gauss-Legendre nodes in phi (rho = sin phi)
_N_T = 256  # periodic trapezoid nodes in the polar angle
_RIM_SAMPLES = 720  # validation points on the boundary ellipse
_SEED_GRID = 61  # seed sample for closest points: grid points per axis
_NEWTON_STEPS = 50
_LINE_SEARCH_HALVINGS = 30
_BISECTIONS = 100
_RIM_BAND = 1e-9  # x²/a² + y²/b² > 1 - _RIM_BAND counts as "on the rim"
# |f| on the rim <= _RIM_TOLERANCE * (1 + max|f|): about sqrt(machine epsilon),
# since a cap with vertical tangents (f ~ sqrt(1 - q)) turns round-off of q into ~1e-8.
_RIM_TOLERANCE = 1e-7
_NEGATIVE_TOLERANCE = 1e-12  # f >= -_NEGATIVE_TOLERANCE inside (m)
_BOUNDARY_FRACTION = 0.1  # Newton iterates keep this share of their distance to the rim


def _as_xy(x, y) -> tuple[np.ndarray, np.ndarray]:
    return np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))


def _as_points(points) -> np.ndarray:
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {points.shape}")
    return points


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


def _project_to_ellipsoid(points: np.ndarray, axes) -> np.ndarray:
    """Closest points on the ellipsoid Σ (q_i/e_i)² = 1 (any dimension), exact.

    Eberly's method: q_i = e_i² p_i / (t + e_i²) with t the largest root of
    Σ (e_i p_i / (t + e_i²))² = 1; written with s = t + min(e)² >= 0 and
    solved by bisection.  The degenerate case (zero components along the
    smallest axis, point inside the central section) is handled explicitly.
    """
    e = np.asarray(axes, dtype=float)
    y = np.abs(points)
    w = e * y
    shift = e**2 - e.min() ** 2
    pole = shift == 0

    def excess(s):
        return np.sum(_sq_ratio(w, s[:, None] + shift), axis=1) - 1.0

    fixed = np.where(pole, 0.0, e**2 * y / np.where(pole, 1.0, shift))
    rest = 1.0 - np.sum((fixed / e) ** 2, axis=1)
    degenerate = np.all(~pole | (y == 0), axis=1) & (rest >= 0)
    lo = np.maximum(np.max(w - shift, axis=1), 0.0)
    hi = np.where(degenerate, 0.0, np.linalg.norm(w, axis=1))
    s = _bisect(excess, lo, hi)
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


def _nearer(p: np.ndarray, best: np.ndarray, candidate: np.ndarray) -> np.ndarray:
    """Row-wise the nearer of two candidate point sets to p (NaN rows lose)."""
    d_best = np.linalg.norm(best - p, axis=1)
    d_cand = np.linalg.norm(candidate - p, axis=1)
    return np.where((d_cand < d_best)[:, None], candidate, best)


def _positive(label: str, value) -> float:
    """A finite, strictly positive number (m or dimensionless), else ValueError."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise ValueError(f"{label} must be a finite number, got {value!r}")
    if value <= 0:
        raise ValueError(f"{label} must be positive, got {value!r}")
    return float(value)


class _ChartProjector:
    """Closest points on a graph z = f(x, y) over the ellipse x²/a² + y²/b² <= 1.

    Works in the chart x = a ξ √(2 − σ), y = b η √(2 − σ), σ = ξ² + η² <= 1,
    which maps the unit disk onto the ellipse with 1 − x²/a² − y²/b² = (1 − σ)²:
    caps with vertical tangents at the rim (f ~ √(1 − x²/a² − y²/b²)) become
    smooth in (ξ, η), and the centre is regular.  Each point is seeded from the
    nearest of a dense surface sample (KD-tree) and refined by damped Newton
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
        self._position = lambdify_stack(position, (xi, eta))
        self._jet = lambdify_stack(position + first + second, (xi, eta))
        g1, g2 = np.meshgrid(*(2 * [np.linspace(-1.0, 1.0, _SEED_GRID)]))
        keep = g1**2 + g2**2 < 1.0  # the rim itself has its own exact candidate
        self._seeds = np.column_stack([g1[keep], g2[keep]])
        self._tree = cKDTree(self._position(*self._seeds.T).T)

    def project(self, p: np.ndarray) -> np.ndarray:
        """Local minimiser (N, 3) of |X(ξ, η) − p|² from the nearest sample."""
        xi, eta = self._seeds[self._tree.query(p)[1]].T
        e = self._energy(p, xi, eta)
        todo = np.arange(len(p))
        with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
            for _ in range(_NEWTON_STEPS):
                w1, w2, q = xi[todo], eta[todo], p[todo]
                d1, d2 = self._newton_step(q, w1, w2)
                # At the rim with a step leaving the disk: the rim candidate decides.
                outward = (w1**2 + w2**2 >= 1.0 - 1e-6) & (w1 * d1 + w2 * d2 > 0)
                keep = (np.hypot(d1, d2) > 1e-14) & ~outward
                todo, w1, w2, d1, d2, q = (v[keep] for v in (todo, w1, w2, d1, d2, q))
                if todo.size == 0:
                    break
                w1, w2, en, descended = self._line_search(q, w1, w2, e[todo], d1, d2)
                todo, w1, w2, en = (v[descended] for v in (todo, w1, w2, en))  # others converged
                xi[todo], eta[todo], e[todo] = w1, w2, en
        m = np.sqrt(2.0 - xi**2 - eta**2)
        x, y = self._a * xi * m, self._b * eta * m
        return np.column_stack([x, y, self._height(x, y)])

    def _energy(self, p, xi, eta) -> np.ndarray:
        return np.sum((self._position(xi, eta) - p.T) ** 2, axis=0)

    def _newton_step(self, p, xi, eta) -> tuple[np.ndarray, np.ndarray]:
        """Newton (or Gauss-Newton) step for ½|X(ξ, η) − p|²."""
        jet = self._jet(xi, eta)
        r = jet[0:3] - p.T
        d1, d2 = jet[3:6], jet[6:9]
        g1, g2 = np.sum(r * d1, axis=0), np.sum(r * d2, axis=0)
        j11, j12, j22 = np.sum(d1 * d1, axis=0), np.sum(d1 * d2, axis=0), np.sum(d2 * d2, axis=0)
        h11 = j11 + np.sum(r * jet[9:12], axis=0)
        h12 = j12 + np.sum(r * jet[12:15], axis=0)
        h22 = j22 + np.sum(r * jet[15:18], axis=0)
        definite = (h11 > 0) & (h11 * h22 - h12**2 > 1e-12 * h11 * h22)
        h11, h12, h22 = (np.where(definite, h, j) for h, j in ((h11, j11), (h12, j12), (h22, j22)))
        det = h11 * h22 - h12**2
        return -(h22 * g1 - h12 * g2) / det, -(h11 * g2 - h12 * g1) / det

    def _line_search(self, p, xi, eta, e, dxi, deta):
        """Backtracking along (dξ, dη), inside the disk, until the energy drops.

        Steps below the energy's round-off resolution (1e-8) are taken in
        full.  Returns the new (ξ, η), its energy and where it was accepted.
        """
        trusted = np.hypot(dxi, deta) < 1e-8
        alpha = _step_limit(xi, eta, dxi, deta)
        for _ in range(_LINE_SEARCH_HALVINGS):
            xn, yn = xi + alpha * dxi, eta + alpha * deta
            en = self._energy(p, xn, yn)
            worse = ~trusted & ~(en < e)
            if not worse.any():
                break
            alpha = np.where(worse, 0.5 * alpha, alpha)
        return xn, yn, en, trusted | (en < e)


def _step_limit(xi, eta, dxi, deta) -> np.ndarray:
    """Largest α <= 1 keeping 1 − |w + α d|² >= τ (1 − |w|²), w = (ξ, η).

    A fraction-to-the-boundary rule (τ = _BOUNDARY_FRACTION): iterates
    approach the rim of the unit disk at most tenfold per step.
    """
    shrink = (1.0 - _BOUNDARY_FRACTION) * np.maximum(1.0 - xi**2 - eta**2, 0.0)
    A = dxi**2 + deta**2
    B = 2.0 * (xi * dxi + eta * deta)
    with np.errstate(divide="ignore", invalid="ignore"):
        root = 2.0 * shrink / (B + np.sqrt(B**2 + 4.0 * A * shrink))
    return np.where(np.isfinite(root), np.minimum(root, 1.0), 1.0)


@dataclass(frozen=True)
class Target:
    """A target surface z = f(x, y) >= 0 over the ellipse x²/a² + y²/b² <= 1.

    ``a`` and ``b`` (m) are the semi-axes of the final boundary along x and y;
    ``params`` holds the paper's parameters (r_F, h_P, A_G, sigma, a_E, b_E,
    c_E in m) for the built-in kinds and is empty for formula targets, whose
    height field is the text ``formula`` in x and y (m).
    """

    name: str
    a: float
    b: float
    params: dict[str, float] = field(hash=False)
    kind: str
    formula: str | None = None

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"unknown target kind {self.kind!r} (valid: {', '.join(KINDS)})")
        object.__setattr__(self, "params", self._checked_params())
        object.__setattr__(self, "a", _positive("a", self.a))
        object.__setattr__(self, "b", _positive("b", self.b))
        if (self.kind == "formula") != (self.formula is not None):
            raise ValueError(
                f"target {self.name!r}: a formula is required exactly for kind 'formula'"
            )
        if self.kind != "formula":
            self._check_builtin_axes()
        self._check_surface()

    def __getstate__(self):
        # Cached helpers (lambdified functions, KD-tree) are rebuilt on demand.
        return {f.name: getattr(self, f.name) for f in fields(self)}

    # -- construction checks -------------------------------------------------

    def _checked_params(self) -> dict[str, float]:
        required = _BUILTIN_FORMULAS[self.kind][1] if self.kind != "formula" else ()
        given = dict(self.params)
        unknown = sorted(set(given) - set(required))
        missing = [k for k in required if k not in given]
        if unknown or missing:
            raise ValueError(
                f"target {self.name!r} ({self.kind}): unknown parameters {unknown}, "
                f"missing parameters {missing} (expected: {list(required)})"
            )
        return {k: _positive(k, given[k]) for k in required}

    def _check_builtin_axes(self) -> None:
        p = self.params
        axes = (p["a_E"], p["b_E"]) if self.kind == "semi-ellipsoid" else (p["r_F"], p["r_F"])
        if not np.allclose((self.a, self.b), axes, rtol=1e-12, atol=0):
            raise ValueError(
                f"target {self.name!r}: semi-axes (a, b) = ({self.a}, {self.b}) "
                f"do not match the {self.kind} parameters {axes}"
            )

    def _check_surface(self) -> None:
        """Finite, non-negative inside, zero on the rim, not identically zero.

        Checked on 720 rim points and a 60 x 120 polar grid inside; the error
        quotes the formula and the worst offending point.
        """
        label = f"target {self.name!r} with height formula {self._surface.text!r}"
        t = np.linspace(0.0, 2.0 * np.pi, _RIM_SAMPLES, endpoint=False)
        rho = np.linspace(0.0, 1.0, 61)[:-1, None]
        rim_x, rim_y = self.a * np.cos(t), self.b * np.sin(t)
        in_x, in_y = (
            (self.a * rho * np.cos(t[::6])).ravel(),
            (self.b * rho * np.sin(t[::6])).ravel(),
        )
        rim, inner = self._values_in_domain(rim_x, rim_y), self._values_in_domain(in_x, in_y)
        for xs, ys, zs in ((rim_x, rim_y, rim), (in_x, in_y, inner)):
            if not np.all(np.isfinite(zs)):
                i = int(np.argmax(~np.isfinite(zs)))
                raise ValueError(
                    f"{label}: not finite at (x, y) = ({xs[i]:.6g}, {ys[i]:.6g}): {zs[i]}"
                )
        scale = float(np.max(np.abs(inner)))
        if scale == 0.0:
            raise ValueError(f"{label}: identically zero over the domain (nothing to build)")
        i = int(np.argmax(np.abs(rim)))
        if abs(rim[i]) > _RIM_TOLERANCE * (1.0 + scale):
            raise ValueError(
                f"{label}: not zero on the boundary ellipse (a = {self.a}, b = {self.b}): "
                f"f({rim_x[i]:.6g}, {rim_y[i]:.6g}) = {rim[i]:.6g}"
            )
        i = int(np.argmin(inner))
        if inner[i] < -_NEGATIVE_TOLERANCE:
            raise ValueError(
                f"{label}: negative inside the boundary: "
                f"f({in_x[i]:.6g}, {in_y[i]:.6g}) = {inner[i]:.6g}"
            )

    # -- surface description -------------------------------------------------

    @cached_property
    def _surface(self) -> HeightFormula:
        if self.kind == "formula":
            return parse_height_formula(self.formula)
        return parse_height_formula(_BUILTIN_FORMULAS[self.kind][0], self.params)

    @cached_property
    def _symmetric_xy(self) -> bool:
        return self._surface.is_symmetric_xy()

    @property
    def symmetric(self) -> bool:
        """True for a circular boundary and f(x, y) == f(y, x): designs use 2h genes."""
        return self.a == self.b and self._symmetric_xy

    def _q(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return (x / self.a) ** 2 + (y / self.b) ** 2

    def inside(self, x, y) -> np.ndarray:
        """Boolean array: (x, y) (m) lies in the closed ellipse x²/a² + y²/b² <= 1."""
        x, y = _as_xy(x, y)
        return self._q(x, y) <= 1.0

    def _values_in_domain(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """f(x, y) with NaN on the rim band read as 0 (round-off of a vanishing radicand)."""
        z = self._surface.f(x, y)
        return np.where(np.isnan(z) & (self._q(x, y) > 1.0 - _RIM_BAND), 0.0, z)

    def height(self, x, y) -> np.ndarray:
        """z = f(x, y) (m) inside the boundary; 0 outside it.

        Round-off at the rim (a tiny negative radicand) gives 0, never NaN, and
        round-off below zero is clipped to 0.
        """
        x, y = _as_xy(x, y)
        z = np.zeros(x.shape)
        inside = self._q(x, y) <= 1.0
        z[inside] = np.maximum(self._values_in_domain(x[inside], y[inside]), 0.0)
        return z

    def height_gradient(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """(f_x, f_y) (dimensionless) inside the boundary, 0 outside it.

        Symbolic derivatives of the height field; unbounded (inf or NaN) on the
        rim of caps with vertical tangents (hemisphere, semi-ellipsoid).
        """
        x, y = _as_xy(x, y)
        inside = self._q(x, y) <= 1.0
        slopes = []
        for derivative in (self._surface.f_x, self._surface.f_y):
            g = np.zeros(x.shape)
            g[inside] = derivative(x[inside], y[inside])
            slopes.append(g)
        return slopes[0], slopes[1]

    def residual(self, points) -> np.ndarray:
        """Γ(x, y, z) of eqs. (1)-(4) as printed, for points (N, 3) in m.

        hemisphere x² + y² + z² − r_F² (m²); paraboloid x²/r_F² + y²/r_F² +
        z/h_P − 1 (dimensionless); Gaussian and formula targets f(x, y) − z (m,
        the formula itself, also outside the boundary);
        semi-ellipsoid x²/a_E² + y²/b_E² + z²/c_E² − 1 (dimensionless).
        """
        x, y, z = _as_points(points).T
        p = self.params
        if self.kind == "hemisphere":
            return x**2 + y**2 + z**2 - p["r_F"] ** 2
        if self.kind == "paraboloid":
            return x**2 / p["r_F"] ** 2 + y**2 / p["r_F"] ** 2 + z / p["h_P"] - 1.0
        if self.kind == "semi-ellipsoid":
            return x**2 / p["a_E"] ** 2 + y**2 / p["b_E"] ** 2 + z**2 / p["c_E"] ** 2 - 1.0
        return self._surface.f(x, y) - z

    # -- integrals (eqs. (19)-(21)) ------------------------------------------

    @cached_property
    def _integrals(self) -> tuple[float, float]:
        """(area m², volume m³) by quadrature on x = a sinφ cos t, y = b sinφ sin t.

        ρ = sin φ removes the inverse-square-root rim singularity of the area
        integrand of caps with vertical tangents; Gauss-Legendre in φ on
        [0, π/2], periodic trapezoid rule in t.
        """
        nodes, weights = np.polynomial.legendre.leggauss(_N_PHI)
        phi = 0.25 * np.pi * (nodes + 1.0)
        t = np.linspace(0.0, 2.0 * np.pi, _N_T, endpoint=False)
        rho = np.sin(phi)[:, None]
        x, y = self.a * rho * np.cos(t), self.b * rho * np.sin(t)
        dA = (self.a * self.b * 0.25 * np.pi * 2.0 * np.pi / _N_T) * (
            (weights * np.sin(phi) * np.cos(phi))[:, None]
        )
        fx, fy = self._surface.f_x(x, y), self._surface.f_y(x, y)
        area = float(np.sum(dA * np.sqrt(1.0 + fx**2 + fy**2)))
        volume = float(np.sum(dA * self.height(x, y)))
        return area, volume

    def area(self) -> float:
        """Surface area (m²) of the graph over the elliptic domain."""
        return self._integrals[0]

    def volume(self) -> float:
        """Volume (m³) between the surface and the ground over the domain."""
        return self._integrals[1]

    def initial_footprint_semi_axes(self) -> tuple[float, float]:
        """(R_Ia, R_Ib) (m) of eqs. (20a,b): the ellipse of the target's surface area
        with the boundary's aspect ratio; both equal R_I of eq. (19) for a circle."""
        area = self.area()
        return (
            math.sqrt(area * self.a / (math.pi * self.b)),
            math.sqrt(area * self.b / (math.pi * self.a)),
        )

    def equivalent_radius(self, reading: str = "text") -> float:
        """R_eq (m) of eq. (21), the length that normalises the fitness (22).

        The text defines R_eq as the radius of the hemisphere whose volume is
        the target's volume V, i.e. reading "text" (default):
        R_eq = (3 V / (2π))^(1/3), which gives r_F for the hemisphere.  Eq. (21)
        is printed as R_eq = (3/2 · π · V)^(1/3): reading "printed".
        """
        volume = self.volume()
        if reading == "text":
            return (3.0 * volume / (2.0 * math.pi)) ** (1.0 / 3.0)
        if reading == "printed":
            return (1.5 * math.pi * volume) ** (1.0 / 3.0)
        raise ValueError(f"unknown R_eq reading {reading!r} (valid: 'text', 'printed')")

    # -- closest points ------------------------------------------------------

    def closest_points(self, points) -> tuple[np.ndarray, np.ndarray]:
        """Closest points (N, 3) on the target patch and distances (N,), in m.

        The patch is the graph over the closed elliptic domain; its rim is the
        boundary ellipse at z = 0.  Hemisphere: radial projection; semi-
        ellipsoid: exact ellipsoid projection (and, below ground, the exact
        critical points of the upper half and the rim); other kinds: seeded
        damped Newton in a smooth chart of the domain, compared with the rim.
        """
        p = _as_points(points)
        if self.kind == "hemisphere":
            q = self._closest_hemisphere(p)
        elif self.kind == "semi-ellipsoid":
            q = self._closest_semi_ellipsoid(p)
        else:
            q = _nearer(p, self._chart_projector.project(p), self._closest_on_rim(p))
        return q, np.linalg.norm(p - q, axis=1)

    def _closest_on_rim(self, p: np.ndarray) -> np.ndarray:
        q = _project_to_ellipsoid(p[:, :2], (self.a, self.b))
        return np.column_stack([q, np.zeros(len(p))])

    def _closest_hemisphere(self, p: np.ndarray) -> np.ndarray:
        r = self.params["r_F"]
        norm = np.linalg.norm(p, axis=1)[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            q = np.where(norm > 0, r * p / norm, np.array([0.0, 0.0, r]))
        below = p[:, 2] < 0
        return np.where(below[:, None], self._closest_on_rim(p), q)

    def _closest_semi_ellipsoid(self, p: np.ndarray) -> np.ndarray:
        axes = (self.params["a_E"], self.params["b_E"], self.params["c_E"])
        q = _project_to_ellipsoid(p, axes)
        below = p[:, 2] < 0
        if below.any():
            pb = p[below]
            best = self._closest_on_rim(pb)
            for candidate in _upper_critical_points(pb, axes):
                best = _nearer(pb, best, candidate)
            q[below] = best
        return q

    @cached_property
    def _chart_projector(self) -> _ChartProjector:
        return _ChartProjector(self._surface, self.a, self.b, self._values_in_domain)


# -- constructors ------------------------------------------------------------


@lru_cache(maxsize=1)
def _paper_parameters() -> dict[str, dict[str, float]]:
    """Parameters of the four paper targets from the package's data/paper.yaml."""
    text = resources.files("gridshell").joinpath("data/paper.yaml").read_text(encoding="utf-8")
    targets = yaml.safe_load(text)["targets"]
    return {
        kind: {k: float(v) for k, v in targets[kind].items() if k != "equation"}
        for kind in PAPER_TARGETS
    }


def _builtin_target(name: str, kind: str, params: Mapping[str, float]) -> Target:
    p = dict(params)
    a, b = (
        (p.get("a_E"), p.get("b_E")) if kind == "semi-ellipsoid" else (p.get("r_F"), p.get("r_F"))
    )
    return Target(name=name, a=a, b=b, params=p, kind=kind)


def paper_target(name: str) -> Target:
    """One of the paper's four targets (eqs. (1)-(4)) with the paper's parameters."""
    if name not in PAPER_TARGETS:
        raise ValueError(f"unknown paper target {name!r} (valid: {', '.join(PAPER_TARGETS)})")
    return _builtin_target(name, name, _paper_parameters()[name])


def formula_target(name: str, formula: str, a: float, b: float) -> Target:
    """A user target z = f(x, y) (formula text in x, y, metres) over semi-axes a, b (m)."""
    return Target(name=name, a=a, b=b, params={}, kind="formula", formula=formula)


def target_from_config(name: str, spec: Mapping) -> Target:
    """Target from a config mapping.

    Either ``{"kind": "<paper target>"}`` with optional parameter overrides
    given as keys (``{"kind": "paraboloid", "h_P": 0.3}``) or under
    ``"params"``, or ``{"formula": "...", "a": 0.6, "b": 0.4}`` (``"kind":
    "formula"`` optional).
    """
    if not isinstance(spec, Mapping):
        raise ValueError(f"target {name!r}: spec must be a mapping, got {type(spec).__name__}")
    if "formula" in spec or spec.get("kind") == "formula":
        return _formula_from_config(name, spec)
    if "kind" not in spec:
        raise ValueError(
            f"target {name!r}: spec needs 'kind' ({', '.join(PAPER_TARGETS)}) or 'formula'"
        )
    kind = spec["kind"]
    if kind not in PAPER_TARGETS:
        raise ValueError(f"target {name!r}: unknown kind {kind!r} (valid: {', '.join(KINDS)})")
    overrides = {k: v for k, v in spec.items() if k not in ("kind", "params")}
    nested = spec.get("params", {})
    if not isinstance(nested, Mapping):
        raise ValueError(f"target {name!r}: 'params' must be a mapping")
    allowed = _BUILTIN_FORMULAS[kind][1]
    unknown = sorted((set(overrides) | set(nested)) - set(allowed))
    if unknown:
        raise ValueError(
            f"target {name!r} ({kind}): unknown keys {unknown} "
            f"(allowed: kind, params, {', '.join(allowed)})"
        )
    return _builtin_target(name, kind, _paper_parameters()[kind] | dict(nested) | overrides)


def _formula_from_config(name: str, spec: Mapping) -> Target:
    allowed = {"kind", "formula", "a", "b"}
    unknown = sorted(set(spec) - allowed)
    missing = sorted({"formula", "a", "b"} - set(spec))
    if unknown or missing:
        raise ValueError(
            f"target {name!r} (formula): unknown keys {unknown}, missing keys {missing} "
            f"(expected: formula, a, b)"
        )
    return formula_target(name, spec["formula"], spec["a"], spec["b"])

"""Target surfaces z = f(x, y) over an elliptic final boundary (section 2).

The four surfaces of the paper, eqs. (1)-(4), and user formula targets are
all graphs over the ellipse x²/a² + y²/b² <= 1 that vanish on its rim, where
the rod ends sit on the ground.  A :class:`Target` provides the printed
residual Γ, heights and slopes, the surface area and volume needed by
eqs. (19)-(21), and the closest points used by the fitness (geometry in
:mod:`gridshell.surfaces.closest`).  Targets from a config mapping or a
formula text are built in :mod:`gridshell.surfaces.from_config`.  Lengths
are in metres, areas in m², volumes in m³.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from functools import cached_property, lru_cache
from importlib import resources

import numpy as np
import yaml

from gridshell.surfaces.closest import (
    ChartProjector,
    closest_on_hemisphere,
    closest_on_rim,
    closest_on_semi_ellipsoid,
    distances,
    nearer_of,
)
from gridshell.surfaces.formula import HeightFormula, parse_height_formula

PAPER_TARGETS = ("hemisphere", "paraboloid", "gaussian", "semi-ellipsoid")
KINDS = (*PAPER_TARGETS, "formula")

#: Height field of each paper target and the names of the parameters it needs.
BUILTIN_FORMULAS = {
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
_RIM_BAND = 1e-9  # x²/a² + y²/b² > 1 - _RIM_BAND counts as "on the rim"
# |f| on the rim <= _RIM_TOLERANCE * (1 + max|f|): about sqrt(machine epsilon),
# since a cap with vertical tangents (f ~ sqrt(1 - q)) turns round-off of q into ~1e-8.
_RIM_TOLERANCE = 1e-7
_NEGATIVE_TOLERANCE = 1e-12  # f >= -_NEGATIVE_TOLERANCE inside (m)
# A point within this share of the boundary's size of its rim candidate is on the rim: no point
# of the patch can be nearer by more than round-off.
_ON_RIM = 1e-14


def _as_xy(x, y) -> tuple[np.ndarray, np.ndarray]:
    return np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))


def _as_points(points) -> np.ndarray:
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {points.shape}")
    return points


def _positive(label: str, value) -> float:
    """A finite, strictly positive number (m or dimensionless), else ValueError."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise ValueError(f"{label} must be a finite number, got {value!r}")
    if value <= 0:
        raise ValueError(f"{label} must be positive, got {value!r}")
    return float(value)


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
        required = BUILTIN_FORMULAS[self.kind][1] if self.kind != "formula" else ()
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
        return parse_height_formula(BUILTIN_FORMULAS[self.kind][0], self.params)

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
        nan = np.isnan(z)
        return np.where(nan & (self._q(x, y) > 1.0 - _RIM_BAND), 0.0, z) if nan.any() else z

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
        the formula itself, also outside the boundary; f read as 0, the ground,
        where it has no value on or beyond the rim, e.g. a cap's negative radicand,
        which round-off gives at rod ends on the boundary); semi-ellipsoid
        x²/a_E² + y²/b_E² + z²/c_E² − 1 (dimensionless).
        """
        x, y, z = _as_points(points).T
        p = self.params
        if self.kind == "hemisphere":
            return x**2 + y**2 + z**2 - p["r_F"] ** 2
        if self.kind == "paraboloid":
            return x**2 / p["r_F"] ** 2 + y**2 / p["r_F"] ** 2 + z / p["h_P"] - 1.0
        if self.kind == "semi-ellipsoid":
            return x**2 / p["a_E"] ** 2 + y**2 / p["b_E"] ** 2 + z**2 / p["c_E"] ** 2 - 1.0
        return self._values_in_domain(x, y) - z

    def residual_gradient(self, points) -> np.ndarray:
        """dΓ/d(x, y, z) of :meth:`residual` at points (N, 3) in m, shape (N, 3) (Γ's unit
        per m), e.g. for the derivative of eq. (22) with respect to node positions."""
        x, y, z = _as_points(points).T
        p = self.params
        if self.kind == "hemisphere":
            return np.stack([2.0 * x, 2.0 * y, 2.0 * z], axis=1)
        if self.kind == "paraboloid":
            r2 = p["r_F"] ** 2
            return np.stack([2.0 * x / r2, 2.0 * y / r2, np.full_like(z, 1.0 / p["h_P"])], axis=1)
        if self.kind == "semi-ellipsoid":
            axes = np.array([p["a_E"], p["b_E"], p["c_E"]])
            return 2.0 * np.stack([x, y, z], axis=1) / axes**2
        f_x, f_y = self._surface.f_x, self._surface.f_y
        return np.stack(np.broadcast_arrays(f_x(x, y), f_y(x, y), -1.0), axis=1).astype(float)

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
        rim = (self.a, self.b)
        if self.kind == "hemisphere":
            q = closest_on_hemisphere(p, self.params["r_F"], rim)
        elif self.kind == "semi-ellipsoid":
            axes = (self.params["a_E"], self.params["b_E"], self.params["c_E"])
            q = closest_on_semi_ellipsoid(p, axes, rim)
        else:
            return self._closest_by_chart(np.ascontiguousarray(p, dtype=float), rim)
        return q, distances(p, q)

    def _closest_by_chart(self, p: np.ndarray, rim) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`closest_points` of a graph without an exact projection: the nearer of the
        chart's local minimum and the rim (NaN chart rows lose); a point on the rim (a rod end)
        is its own closest point, with no chart search. Each distance is computed once."""
        on_rim = closest_on_rim(p, rim)
        to_rim = distances(p, on_rim)
        on_chart = self._chart_projector.project(p, to_rim <= _ON_RIM * max(rim))
        return nearer_of(p, on_rim, to_rim, on_chart)

    @cached_property
    def _chart_projector(self) -> ChartProjector:
        return ChartProjector(self._surface, self.a, self.b, self._values_in_domain)


# -- paper targets -------------------------------------------------------------


@lru_cache(maxsize=1)
def _paper_parameter_table() -> dict[str, dict[str, float]]:
    """Parameters of the four paper targets from the package's data/paper.yaml."""
    text = resources.files("gridshell").joinpath("data/paper.yaml").read_text(encoding="utf-8")
    targets = yaml.safe_load(text)["targets"]
    return {
        kind: {k: float(v) for k, v in targets[kind].items() if k != "equation"}
        for kind in PAPER_TARGETS
    }


def paper_parameters(kind: str) -> dict[str, float]:
    """The paper's parameters (m) of the paper target ``kind``, as a fresh dict."""
    return dict(_paper_parameter_table()[kind])


def builtin_target(name: str, kind: str, params: Mapping[str, float]) -> Target:
    """A target of a paper ``kind`` with the given parameters (m).

    The semi-axes of the boundary follow from the parameters: (a_E, b_E) for
    the semi-ellipsoid, (r_F, r_F) otherwise.
    """
    p = dict(params)
    a, b = (
        (p.get("a_E"), p.get("b_E")) if kind == "semi-ellipsoid" else (p.get("r_F"), p.get("r_F"))
    )
    return Target(name=name, a=a, b=b, params=p, kind=kind)


def paper_target(name: str) -> Target:
    """One of the paper's four targets (eqs. (1)-(4)) with the paper's parameters."""
    if name not in PAPER_TARGETS:
        raise ValueError(f"unknown paper target {name!r} (valid: {', '.join(PAPER_TARGETS)})")
    return builtin_target(name, name, paper_parameters(name))

"""Geometric constraints GC1-GC7 of the paper (sections 2 and 4.1).

GC1-GC6 depend only on the quarter geometry and are checked before any simulation; each
violation is reported by name with the offending values in a :class:`ConstraintReport`
(never raised). GC7 (no node below the ground, z >= 0) needs the simulated shape and is the
separate function :func:`check_gc7`.

The radius bounds of GC3 are configurable. The paper's Table 1 prints R in [1, 3] m, but every
optimal radius of its own Table 2 lies below 1 m (0.39-0.78 m), so that range cannot be the one
used; our default, ``R in [0.1, 3.0] m``, contains the Table 2 optimum.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations

import numpy as np

from gridshell.design.genes import HALF_PI, QuarterGeometry


@dataclass(frozen=True)
class ConstraintSettings:
    """Bounds and thresholds of GC3 and GC5 (lengths in m, angles in rad).

    ``min_angle_gap`` (L_theta) and ``min_final_angle_gap`` (L_Ftheta) keep two rods of one
    family from getting too close in the footprint and on the final boundary (GC5, optional in
    the paper: set them to 0 to disable). ``tolerance`` absorbs round-off in the equalities.
    """

    radius_bounds: tuple[float, float] = (0.1, 3.0)
    angle_bounds: tuple[float, float] = (0.0, HALF_PI)
    min_angle_gap: float = 0.02
    min_final_angle_gap: float = 0.02
    tolerance: float = 1e-9

    def __post_init__(self):
        for name in ("radius_bounds", "angle_bounds"):
            lo, hi = getattr(self, name)
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise ValueError(f"{name} must be finite with lower < upper, got {(lo, hi)}")
        if self.radius_bounds[0] <= 0:
            raise ValueError(f"radius_bounds lower bound must be > 0, got {self.radius_bounds}")
        for name in ("min_angle_gap", "min_final_angle_gap", "tolerance"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")


@dataclass(frozen=True)
class Violation:
    """One violated constraint: its name (e.g. ``'GC4a'``), what offended, in words, and by
    how much (``amount`` >= 0, in the constraint's own unit: m for offsets, radii and
    spacings, rad for angles), so that optimisers can rank infeasible designs smoothly."""

    constraint: str
    detail: str
    amount: float = 0.0


@dataclass(frozen=True)
class ConstraintReport:
    """Outcome of the pre-simulation checks GC1-GC6."""

    violations: tuple[Violation, ...] = field(default_factory=tuple)

    @property
    def ok(self) -> bool:
        return not self.violations

    @property
    def total_amount(self) -> float:
        """Sum of the violation amounts (m and rad added as numbers; 0 when feasible)."""
        return float(sum(v.amount for v in self.violations))

    @property
    def names(self) -> list[str]:
        """Names of the violated constraints, in check order, without repeats."""
        return list(dict.fromkeys(v.constraint for v in self.violations))

    def summary(self) -> str:
        if self.ok:
            return "GC1-GC6 satisfied"
        return "; ".join(f"{v.constraint}: {v.detail}" for v in self.violations)


def _gc1(q: QuarterGeometry, tol: float):
    checks = (
        ("GC1a", "theta_x1", q.theta_x[0], 0.0),
        ("GC1a", "theta_y1", q.theta_y[0], HALF_PI),
        ("GC1b", "theta_Fx1", q.theta_Fx[0], 0.0),
        ("GC1b", "theta_Fy1", q.theta_Fy[0], HALF_PI),
    )
    for name, label, value, expected in checks:
        if abs(value - expected) > tol:
            yield Violation(
                name, f"{label} = {value:.6g}, must be {expected:.6g}", abs(value - expected)
            )


def _gc2(q: QuarterGeometry, tol: float):
    families = (("GC2a", "x", q.x_offsets()), ("GC2b", "y", q.y_offsets()))
    for name, fam, offsets in families:
        spacing = offsets[1]
        for i in range(2, q.h):
            expected = i * spacing
            if abs(offsets[i] - expected) > tol * max(1.0, abs(expected)):
                yield Violation(
                    name,
                    f"rod {fam}{i + 1} sits at {offsets[i]:.6g} m, equal "
                    f"spacing needs {expected:.6g} m",
                    abs(offsets[i] - expected),
                )


def _gc3(q: QuarterGeometry, s: ConstraintSettings):
    (r_lo, r_hi), (t_lo, t_hi) = s.radius_bounds, s.angle_bounds
    tol = s.tolerance
    for fam, radii, angles, finals, suffix in (
        ("x", q.R_x, q.theta_x, q.theta_Fx, "a"),
        ("y", q.R_y, q.theta_y, q.theta_Fy, "b"),
    ):
        for i, r in enumerate(radii):
            if not (r_lo - tol <= r <= r_hi + tol):
                yield Violation(
                    f"GC3{suffix}",
                    f"R_{fam}{i + 1} = {r:.6g} m outside [{r_lo:g}, {r_hi:g}]",
                    max(r_lo - r, r - r_hi),
                )
        angle_suffix = "c" if fam == "x" else "d"
        for label, values in ((f"theta_{fam}", angles), (f"theta_F{fam}", finals)):
            for i, t in enumerate(values[1:], start=1):  # rod 1's angles are fixed by GC1
                if not (t_lo - tol <= t <= t_hi + tol):
                    yield Violation(
                        f"GC3{angle_suffix}",
                        f"{label}{i + 1} = {t:.6g} rad outside [{t_lo:g}, {t_hi:g}]",
                        max(t_lo - t, t - t_hi),
                    )


def _gc4(q: QuarterGeometry, tol: float):
    """Every x-rod must cross rod y1 and every y-rod rod x1, so no rod is left loose."""
    for name, fam, offsets, limit, other in (
        ("GC4a", "x", q.x_offsets(), q.y_half_lengths()[0], "R_y1"),
        ("GC4b", "y", q.y_offsets(), q.x_half_lengths()[0], "R_x1"),
    ):
        for i, off in enumerate(offsets):
            if off > limit + tol:
                yield Violation(
                    name,
                    f"rod {fam}{i + 1} at offset {off:.6g} m misses rod "
                    f"{'y1' if fam == 'x' else 'x1'} (half length "
                    f"{other} = {limit:.6g} m)",
                    off - limit,
                )


def _gc5(q: QuarterGeometry, s: ConstraintSettings):
    sets = (
        ("GC5a", "theta_x", q.theta_x, s.min_angle_gap),
        ("GC5a", "theta_y", q.theta_y, s.min_angle_gap),
        ("GC5b", "theta_Fx", q.theta_Fx, s.min_final_angle_gap),
        ("GC5b", "theta_Fy", q.theta_Fy, s.min_final_angle_gap),
    )
    for name, label, values, gap in sets:
        for i, j in combinations(range(len(values)), 2):
            if abs(values[i] - values[j]) < gap - s.tolerance:
                yield Violation(
                    name,
                    f"|{label}{i + 1} - {label}{j + 1}| = "
                    f"{abs(values[i] - values[j]):.4g} rad < {gap:g}",
                    gap - abs(values[i] - values[j]),
                )


def _gc6(q: QuarterGeometry, tol: float):
    """Rod ends keep their angular order from the footprint to the final boundary."""
    labels = [f"x{i + 1}" for i in range(q.h)] + [f"y{i + 1}" for i in range(q.h)]
    theta = np.concatenate([q.theta_x, q.theta_y])
    final = np.concatenate([q.theta_Fx, q.theta_Fy])
    for i, j in combinations(range(len(theta)), 2):
        if theta[i] > theta[j]:
            i, j = j, i
        if final[i] > final[j] + tol:
            yield Violation(
                "GC6",
                f"rod {labels[i]} (theta {theta[i]:.4g}) precedes "
                f"{labels[j]} (theta {theta[j]:.4g}) in the footprint but "
                f"its final angle {final[i]:.4g} > {final[j]:.4g}",
                final[i] - final[j],
            )


def check_constraints(
    quarter: QuarterGeometry, settings: ConstraintSettings | None = None
) -> ConstraintReport:
    """Check GC1-GC6 on a quarter geometry; every violation is listed, none raised."""
    s = settings or ConstraintSettings()
    tol = s.tolerance
    found = [
        *_gc1(quarter, tol),
        *_gc2(quarter, tol),
        *_gc3(quarter, s),
        *_gc4(quarter, tol),
        *_gc5(quarter, s),
        *_gc6(quarter, tol),
    ]
    return ConstraintReport(tuple(found))


def check_gc7(positions: np.ndarray, tolerance: float = 1e-9) -> tuple[bool, float]:
    """GC7: every node at or above the ground, z >= -tolerance (m). Returns (ok, min z)."""
    z = np.asarray(positions, dtype=float)[:, 2]
    z_min = float(z.min()) if z.size else 0.0
    return bool(z_min >= -tolerance), z_min

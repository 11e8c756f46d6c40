"""Full gridshell layout from a quarter geometry: rods, end points and crossings (section 2).

The quarter is mirrored into all four quadrants: the ``n`` rods along x sit at
``y = j * d_x`` for ``j = -(h-1)..(h-1)``, the ``n`` rods along y at ``x = j * d_y``. Each rod
runs between two ends in the flat footprint (z = 0) and its two ends are prescribed to move to
points of the final elliptic boundary (semi-axes ``a`` along x, ``b`` along y).

The final angle ``theta_F`` of a rod end on an ellipse has two readings (paper.yaml,
``ambiguities.final_angle_on_ellipse``):

- ``"polar"`` (default): the end lands where the ray at polar angle ``theta_F`` meets the
  ellipse, ``rho(theta_F) (cos theta_F, sin theta_F)``;
- ``"parametric"``: the ellipse's parametric angle, ``(a cos theta_F, b sin theta_F)``.

On a circle both readings coincide. Lengths in metres, angles in radians.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

from gridshell.design.genes import QuarterGeometry

FinalAngleReading = Literal["polar", "parametric"]
FINAL_ANGLE_READINGS: tuple[str, ...] = get_args(FinalAngleReading)


def check_final_angle_reading(reading: str) -> str:
    """Validate the name of a final-angle reading."""
    if reading not in FINAL_ANGLE_READINGS:
        raise ValueError(
            f"unknown final-angle reading {reading!r}; expected one of {FINAL_ANGLE_READINGS}"
        )
    return reading


def boundary_point(theta_F, a: float, b: float, reading: str = "polar") -> np.ndarray:
    """Point(s) of the ellipse x²/a² + y²/b² = 1 at final angle(s) ``theta_F``, shape (..., 2)."""
    check_final_angle_reading(reading)
    t = np.asarray(theta_F, dtype=float)
    c, s = np.cos(t), np.sin(t)
    if reading == "parametric":
        return np.stack([a * c, b * s], axis=-1)
    rho = a * b / np.sqrt((b * c) ** 2 + (a * s) ** 2)
    return np.stack([rho * c, rho * s], axis=-1)


def final_angle_of_direction(polar_angle, a: float, b: float, reading: str = "polar"):
    """Final angle that places an end on the ray at ``polar_angle`` (radial projection)."""
    check_final_angle_reading(reading)
    t = np.asarray(polar_angle, dtype=float)
    if reading == "polar":
        return t
    return np.arctan2(a * np.sin(t), b * np.cos(t))


@dataclass(frozen=True)
class Rod:
    """One straight rod of the flat footprint.

    ``axis`` is 0 for a rod parallel to x, 1 for one parallel to y; ``offset`` its constant
    coordinate (m); it spans ``[-half_length, +half_length]`` along its axis. ``footprint_ends``
    and ``final_ends`` are (2, 2) arrays ordered from the negative to the positive end; ``label``
    names its quarter rod (``x1``, ``y3``, ...) and side (``+``/``-`` for off-axis rods).
    """

    label: str
    axis: int
    offset: float
    half_length: float
    footprint_ends: np.ndarray
    final_ends: np.ndarray

    @property
    def length(self) -> float:
        return 2.0 * self.half_length

    def arclength(self, along: float) -> float:
        """Arc length from the negative end to the point at coordinate ``along`` (m)."""
        return along + self.half_length


@dataclass(frozen=True)
class GridLayout:
    """Rods and crossings of a whole gridshell; rods ``0..n-1`` are along x, ``n..2n-1`` along y."""

    quarter: QuarterGeometry
    rods: tuple[Rod, ...]
    crossings: np.ndarray  # (c, 2) int: (x-rod index, y-rod index)
    crossing_points: np.ndarray  # (c, 2) float, m
    boundary: tuple[float, float]  # final boundary semi-axes (a, b), m
    final_angle_reading: str

    @property
    def n(self) -> int:
        return self.quarter.n

    @property
    def spacing(self) -> tuple[float, float]:
        """(d_x, d_y): spacing of the rods parallel to x and to y (m)."""
        return self.quarter.spacing_x, self.quarter.spacing_y


def _side_label(prefix: str, quarter_index: int, sign: int) -> str:
    if quarter_index == 1:
        return f"{prefix}1"
    return f"{prefix}{quarter_index}{'+' if sign > 0 else '-'}"


def _rods_along(q: QuarterGeometry, axis: int, a: float, b: float, reading: str) -> list[Rod]:
    """The n rods parallel to ``axis`` (0: x, 1: y), ordered by their offset."""
    if axis == 0:
        offsets, halves, angles, prefix = q.x_offsets(), q.x_half_lengths(), q.theta_Fx, "x"
    else:
        offsets, halves, angles, prefix = q.y_offsets(), q.y_half_lengths(), q.theta_Fy, "y"
    final_quarter = boundary_point(angles, a, b, reading)  # first-quadrant end points
    rods = []
    for j in range(-(q.h - 1), q.h):
        i, sign = abs(j), (1 if j >= 0 else -1)
        offset = sign * offsets[i]
        along, across = final_quarter[i, axis], sign * final_quarter[i, 1 - axis]
        ends = np.zeros((2, 2))
        finals = np.zeros((2, 2))
        for e, s in enumerate((-1.0, 1.0)):
            ends[e, axis], ends[e, 1 - axis] = s * halves[i], offset
            finals[e, axis], finals[e, 1 - axis] = s * along, across
        rods.append(
            Rod(
                _side_label(prefix, i + 1, sign),
                axis,
                float(offset),
                float(halves[i]),
                ends,
                finals,
            )
        )
    return rods


def build_layout(
    quarter: QuarterGeometry, a: float, b: float, final_angle_reading: str = "polar"
) -> GridLayout:
    """Mirror a quarter geometry into the full grid and find all rod crossings.

    Rods x (offset y_j, half length Lx) and y (offset x_k, half length Ly) cross when
    ``|x_k| <= Lx`` and ``|y_j| <= Ly``. Ends on the final boundary use ``final_angle_reading``.
    """
    check_final_angle_reading(final_angle_reading)
    x_rods = _rods_along(quarter, 0, a, b, final_angle_reading)
    y_rods = _rods_along(quarter, 1, a, b, final_angle_reading)
    pairs, points = [], []
    for ix, rx in enumerate(x_rods):
        for iy, ry in enumerate(y_rods):
            if abs(ry.offset) <= rx.half_length and abs(rx.offset) <= ry.half_length:
                pairs.append((ix, len(x_rods) + iy))
                points.append((ry.offset, rx.offset))
    return GridLayout(
        quarter,
        tuple(x_rods + y_rods),
        np.array(pairs, dtype=np.int64).reshape(-1, 2),
        np.array(points, dtype=float).reshape(-1, 2),
        (float(a), float(b)),
        final_angle_reading,
    )

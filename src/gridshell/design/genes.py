"""Chromosome (gene vector) <-> quarter geometry of a gridshell footprint (paper, section 2).

A footprint of ``n`` rods per direction (``n`` odd, ``n >= 5``) is symmetric about the x and y
axes, so a quarter of it is enough: ``h = (n + 1) / 2`` rods along x (x1 on the x axis, x2..xh
above it) and ``h`` rods along y (y1 on the y axis, y2..yh to its right).

Rod ``x_i`` ends in the footprint at polar coordinates ``(R_xi, theta_xi)`` and on the final
boundary at the angle ``theta_Fxi``; likewise for ``y_k``. GC1 fixes ``theta_x1 = theta_Fx1 = 0``
and ``theta_y1 = theta_Fy1 = pi/2``; GC2 (equal spacing) fixes every radius from the spacing
``d_x = R_x2 sin(theta_x2)`` (``d_y = R_y2 cos(theta_y2)``), so only these genes remain:

- symmetric targets (mirror about x = y), ``2h`` genes:
  ``R_x1, R_x2, theta_x2..theta_xh, theta_Fx2..theta_Fxh``;
- asymmetric targets, ``4h`` genes (Table 2's 12-gene order generalised):
  ``R_x1, R_x2, R_y1, R_y2, theta_x2..theta_xh, theta_y2..theta_yh, theta_Fx2..theta_Fxh,
  theta_Fy2..theta_Fyh``.

Lengths in metres, angles in radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

HALF_PI = 0.5 * np.pi


def rods_per_direction(total_rods: int) -> int:
    """Rods per direction ``n`` for a gridshell of ``total_rods = 2 n`` rods (10, 14, ..., 26)."""
    if isinstance(total_rods, bool) or not isinstance(total_rods, (int, np.integer)):
        raise ValueError(f"rod count must be an integer, got {total_rods!r}")
    if total_rods % 2 or total_rods // 2 < 5 or (total_rods // 2) % 2 == 0:
        raise ValueError(
            f"rod count {total_rods} is not valid: need 2n rods with n odd and n >= 5 "
            "(10, 14, 18, 22, 26, ...)"
        )
    return int(total_rods) // 2


def check_rods_per_direction(n: int) -> int:
    """Validate ``n`` rods per direction (odd, >= 5) and return it as an int."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 5 or n % 2 == 0:
        raise ValueError(f"rods per direction must be an odd integer >= 5, got {n!r}")
    return int(n)


def half_count(n: int) -> int:
    """Rods per direction in a quarter, ``h = (n + 1) / 2``."""
    return (check_rods_per_direction(n) + 1) // 2


def gene_count(n: int, symmetric: bool) -> int:
    """Number of genes: ``2h`` for symmetric targets, ``4h`` otherwise."""
    h = half_count(n)
    return 2 * h if symmetric else 4 * h


def gene_names(n: int, symmetric: bool) -> list[str]:
    """Names of the genes in chromosome order (e.g. ``['R_x1', 'R_x2', 'theta_x2', ...]``)."""
    idx = range(2, half_count(n) + 1)
    if symmetric:
        return ["R_x1", "R_x2"] + [f"theta_x{i}" for i in idx] + [f"theta_Fx{i}" for i in idx]
    return (
        ["R_x1", "R_x2", "R_y1", "R_y2"]
        + [f"theta_x{i}" for i in idx]
        + [f"theta_y{i}" for i in idx]
        + [f"theta_Fx{i}" for i in idx]
        + [f"theta_Fy{i}" for i in idx]
    )


@dataclass(frozen=True)
class QuarterGeometry:
    """Polar description of the quarter footprint and its final end angles.

    Arrays have length ``h``; index 0 is rod x1 (resp. y1). ``R_*`` in m, angles in rad.
    GC1 and GC2 hold for geometries made by :func:`decode`; geometries given explicitly (e.g.
    read from a file) may violate them, which :mod:`gridshell.design.constraints` reports.
    """

    R_x: np.ndarray
    theta_x: np.ndarray
    theta_Fx: np.ndarray
    R_y: np.ndarray
    theta_y: np.ndarray
    theta_Fy: np.ndarray

    @property
    def h(self) -> int:
        return len(self.R_x)

    @property
    def n(self) -> int:
        """Rods per direction."""
        return 2 * self.h - 1

    @property
    def spacing_x(self) -> float:
        """Distance d_x between adjacent rods parallel to x (m), ``R_x2 sin(theta_x2)``."""
        return float(self.R_x[1] * np.sin(self.theta_x[1]))

    @property
    def spacing_y(self) -> float:
        """Distance d_y between adjacent rods parallel to y (m), ``R_y2 cos(theta_y2)``."""
        return float(self.R_y[1] * np.cos(self.theta_y[1]))

    def x_offsets(self) -> np.ndarray:
        """y coordinate of each quarter x-rod, ``R_xi sin(theta_xi)`` (m)."""
        return _offsets(self.R_x, np.sin(self.theta_x))

    def x_half_lengths(self) -> np.ndarray:
        """Half length of each quarter x-rod, ``R_xi cos(theta_xi)`` (m)."""
        return self.R_x * np.cos(self.theta_x)

    def y_offsets(self) -> np.ndarray:
        """x coordinate of each quarter y-rod, ``R_yk cos(theta_yk)`` (m)."""
        return _offsets(self.R_y, np.cos(self.theta_y))

    def y_half_lengths(self) -> np.ndarray:
        """Half length of each quarter y-rod, ``R_yk sin(theta_yk)`` (m)."""
        return self.R_y * np.sin(self.theta_y)


def _as_genes(genes, n: int, symmetric: bool) -> np.ndarray:
    g = np.asarray(genes, dtype=float)
    expected = gene_count(n, symmetric)
    kind = "symmetric" if symmetric else "asymmetric"
    if g.ndim != 1 or g.size != expected:
        raise ValueError(
            f"a {kind} design with {n} rods per direction needs {expected} genes "
            f"({', '.join(gene_names(n, symmetric))}), got {g.size}"
        )
    bad = ~np.isfinite(g)
    if bad.any():
        names = gene_names(n, symmetric)
        listing = ", ".join(f"{names[i]}={g[i]}" for i in np.flatnonzero(bad))
        raise ValueError(f"genes must be finite numbers, got {listing}")
    return g


def _offsets(radii: np.ndarray, factors: np.ndarray) -> np.ndarray:
    """Rod offsets ``radii * factors`` (m); +inf for the infinite radius GC2 gives a rod whose
    angle cannot reach its offset (the product would be inf * 0 = nan, which passes GC2)."""
    with np.errstate(invalid="ignore"):
        return np.where(np.isinf(radii), np.inf, radii * factors)


def _radii_from_spacing(R1: float, R2: float, spacing: float, sines: np.ndarray) -> np.ndarray:
    """GC2: rod i sits at offset (i - 1) * spacing, so R_i = (i - 1) * spacing / sin(angle_i)."""
    radii = np.empty(len(sines) + 2)
    radii[0], radii[1] = R1, R2
    k = np.arange(2, len(sines) + 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        derived = k * spacing / sines
    radii[2:] = np.where(sines > 0.0, derived, np.inf)
    return radii


def decode(genes, n: int, symmetric: bool) -> QuarterGeometry:
    """Quarter geometry from a chromosome, applying GC1 and GC2 (see module docstring)."""
    h = half_count(n)
    g = _as_genes(genes, n, symmetric)
    m = h - 1
    if symmetric:
        R_x1, R_x2 = g[0], g[1]
        th_x = np.concatenate([[0.0], g[2 : 2 + m]])
        thF_x = np.concatenate([[0.0], g[2 + m : 2 + 2 * m]])
        R_x = _radii_from_spacing(R_x1, R_x2, R_x2 * np.sin(th_x[1]), np.sin(th_x[2:]))
        return QuarterGeometry(R_x, th_x, thF_x, R_x.copy(), HALF_PI - th_x, HALF_PI - thF_x)
    R_x1, R_x2, R_y1, R_y2 = g[:4]
    th_x = np.concatenate([[0.0], g[4 : 4 + m]])
    th_y = np.concatenate([[HALF_PI], g[4 + m : 4 + 2 * m]])
    thF_x = np.concatenate([[0.0], g[4 + 2 * m : 4 + 3 * m]])
    thF_y = np.concatenate([[HALF_PI], g[4 + 3 * m : 4 + 4 * m]])
    R_x = _radii_from_spacing(R_x1, R_x2, R_x2 * np.sin(th_x[1]), np.sin(th_x[2:]))
    R_y = _radii_from_spacing(R_y1, R_y2, R_y2 * np.cos(th_y[1]), np.cos(th_y[2:]))
    return QuarterGeometry(R_x, th_x, thF_x, R_y, th_y, thF_y)


def encode(quarter: QuarterGeometry, symmetric: bool) -> np.ndarray:
    """Chromosome of a quarter geometry (inverse of :func:`decode` when GC1/GC2 hold)."""
    q = quarter
    if symmetric:
        return np.concatenate([[q.R_x[0], q.R_x[1]], q.theta_x[1:], q.theta_Fx[1:]])
    return np.concatenate(
        [
            [q.R_x[0], q.R_x[1], q.R_y[0], q.R_y[1]],
            q.theta_x[1:],
            q.theta_y[1:],
            q.theta_Fx[1:],
            q.theta_Fy[1:],
        ]
    )

"""Area-based initial chromosome (paper, section 4.3, eqs. 19-20).

The buckled shell has about the area of its flat footprint, so the initial footprint is the
circle (eq. 19) or ellipse (eq. 20) whose area equals the target's surface area. On it we place
``n`` equally spaced rods per direction: the rods split each diameter into ``n + 1`` equal gaps
(``d_x = 2 R_Ib / (n + 1)``, ``d_y = 2 R_Ia / (n + 1)``), and every rod ends on the guessed
outline. Final angles come from radial projection: each end moves along its own ray from the
origin onto the final boundary, i.e. it keeps its polar angle (converted to the parametric angle
when that reading is chosen).
"""

from __future__ import annotations

import numpy as np

from gridshell.design.genes import QuarterGeometry, encode, half_count
from gridshell.design.layout import final_angle_of_direction


def initial_quarter(
    semi_axes: tuple[float, float],
    n: int,
    boundary: tuple[float, float],
    final_angle_reading: str = "polar",
) -> QuarterGeometry:
    """Quarter geometry of equally spaced rods ending on the ellipse ``semi_axes`` (m)."""
    Ra, Rb = semi_axes
    a, b = boundary
    h = half_count(n)
    k = np.arange(h)
    y_off = k * 2.0 * Rb / (n + 1)  # offsets of the x-rods
    x_end = Ra * np.sqrt(1.0 - (y_off / Rb) ** 2)
    x_off = k * 2.0 * Ra / (n + 1)  # offsets of the y-rods
    y_end = Rb * np.sqrt(1.0 - (x_off / Ra) ** 2)
    theta_x = np.arctan2(y_off, x_end)
    theta_y = np.arctan2(y_end, x_off)
    return QuarterGeometry(
        R_x=np.hypot(x_end, y_off),
        theta_x=theta_x,
        theta_Fx=final_angle_of_direction(theta_x, a, b, final_angle_reading),
        R_y=np.hypot(x_off, y_end),
        theta_y=theta_y,
        theta_Fy=final_angle_of_direction(theta_y, a, b, final_angle_reading),
    )


def initial_genes(target, n: int, final_angle_reading: str = "polar") -> np.ndarray:
    """Initial chromosome for ``target`` with ``n`` rods per direction (eqs. 19-20)."""
    quarter = initial_quarter(
        target.initial_footprint_semi_axes(), n, (target.a, target.b), final_angle_reading
    )
    return encode(quarter, target.symmetric)

"""Reachability of the prescribed rod ends by (nearly) inextensible rods.

Rods barely stretch, so a design can only be built if its prescribed end positions can be
reached without stretching: for each crossing ``c`` of rods ``a`` and ``b`` and each end
``P_a`` of ``a`` and ``P_b`` of ``b`` (final positions),

    |P_a - P_b| <= s_a(c, P_a) + s_b(c, P_b),

where ``s`` is the arc length along the flat rod from the crossing to that end (the two rods
form a path P_a -> c -> P_b of that length). Also each rod's final end-to-end distance must not
exceed its length. The check reports the worst ratio (left side / right side); a ratio above 1
means rods must stretch by at least that factor somewhere. This check is not in the paper.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gridshell.design.layout import GridLayout


@dataclass(frozen=True)
class ReachabilityReport:
    """Worst reachability ratio of a layout and where it occurs.

    ``worst_ratio`` <= 1 means every end can be reached without stretching. ``where`` names the
    rods (and crossing) of the worst case; ``ratios`` holds the worst ratio per crossing.
    """

    worst_ratio: float
    where: str
    ratios: np.ndarray
    rod_ratios: np.ndarray

    @property
    def ok(self) -> bool:
        return bool(self.worst_ratio <= 1.0 + 1e-12)

    def summary(self) -> str:
        state = "reachable" if self.ok else "NOT reachable"
        return f"{state}: worst ratio {self.worst_ratio:.4f} at {self.where}"


def check_reachability(layout: GridLayout) -> ReachabilityReport:
    """Worst ratio of required to available end-to-end distance over crossings and rods."""
    rods = layout.rods
    crossing_ratios = np.zeros(len(layout.crossings))
    worst, where = -np.inf, "no crossing"
    for c, ((ia, ib), point) in enumerate(
        zip(layout.crossings, layout.crossing_points, strict=True)
    ):
        ra, rb = rods[ia], rods[ib]
        along_a, along_b = point[ra.axis], point[rb.axis]
        arcs_a = (ra.arclength(along_a), ra.length - ra.arclength(along_a))
        arcs_b = (rb.arclength(along_b), rb.length - rb.arclength(along_b))
        for ea in range(2):
            for eb in range(2):
                gap = np.linalg.norm(ra.final_ends[ea] - rb.final_ends[eb])
                available = arcs_a[ea] + arcs_b[eb]
                ratio = gap / available if available > 0 else (np.inf if gap > 0 else 0.0)
                crossing_ratios[c] = max(crossing_ratios[c], ratio)
                if ratio > worst:
                    worst = ratio
                    where = (
                        f"crossing {ra.label}/{rb.label} at ({point[0]:.4f}, {point[1]:.4f})"
                        f" m: ends {gap:.4f} m apart, rods give {available:.4f} m"
                    )
    rod_ratios = np.array(
        [np.linalg.norm(r.final_ends[1] - r.final_ends[0]) / r.length for r in rods]
    )
    k = int(np.argmax(rod_ratios))
    if rod_ratios[k] > worst:
        worst = float(rod_ratios[k])
        where = (
            f"rod {rods[k].label}: final end-to-end distance is {rod_ratios[k]:.4f} of its "
            f"length {rods[k].length:.4f} m"
        )
    return ReachabilityReport(float(worst), where, crossing_ratios, rod_ratios)

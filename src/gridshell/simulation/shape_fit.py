"""Fitness of a buckled shape against its target (paper eq. 22) and honest geometric errors.

The paper's fitness is ``mean_i |Gamma(x_i)| / R_eq`` over all nodes, with Gamma the implicit
residual of the target exactly as printed (eqs. 1-4). Gamma is not a distance (for the
hemisphere it is in m²), so we also report the mean and maximum Euclidean distance from the
nodes to the target surface, in metres and relative to R_eq.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ShapeFit:
    """Fitness (eq. 22, both readings of R_eq) and node-to-surface distances (m)."""

    fitness: float
    fitness_printed_req: float
    mean_distance: float
    max_distance: float
    equivalent_radius: float

    @property
    def mean_distance_rel(self) -> float:
        return self.mean_distance / self.equivalent_radius

    @property
    def max_distance_rel(self) -> float:
        return self.max_distance / self.equivalent_radius


def eq22_fitness(positions: np.ndarray, target, reading: str = "text") -> float:
    """Eq. (22): mean absolute residual Gamma over the nodes, divided by R_eq."""
    gamma = target.residual(np.asarray(positions, dtype=float))
    return float(np.mean(np.abs(gamma)) / target.equivalent_radius(reading))


def shape_fit(positions: np.ndarray, target) -> ShapeFit:
    """All fitness measures of node ``positions`` (N, 3) in m against ``target``."""
    p = np.asarray(positions, dtype=float)
    _, dist = target.closest_points(p)
    return ShapeFit(
        fitness=eq22_fitness(p, target, "text"),
        fitness_printed_req=eq22_fitness(p, target, "printed"),
        mean_distance=float(np.mean(dist)),
        max_distance=float(np.max(dist)),
        equivalent_radius=float(target.equivalent_radius("text")),
    )

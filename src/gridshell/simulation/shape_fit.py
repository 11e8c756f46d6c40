"""Fitness of a buckled shape against its target (paper eq. 22) and honest geometric errors.

The paper's fitness is ``mean_i |Gamma(x_i)| / R_eq`` over all nodes, with Gamma the implicit
residual of the target exactly as printed (eqs. 1-4). Gamma is not a distance (for the
hemisphere it is in m²), so we also report the mean and maximum Euclidean distance from the
nodes to the target surface, in metres and relative to R_eq.

The node mean moves with the number of nodes per grid cell, because the nodes it samples move.
The station measures do not: the same eq. (22) residual and distances evaluated on stations
fixed along the rods' rest arc length (:mod:`gridshell.mechanics.stations`), averaged with
rest-length weights. ``fitness`` stays the paper's node mean; ``station_fitness`` is the
resolution-independent one.

A *rod loop* is a rod that leaves the target far between its ends (a long rod bulging above a
flat dome): flagged when a station lies farther than ``LOOP_DISTANCE_REL`` R_eq from the
target, an error no reading of "fits the shape" allows.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

from gridshell.mechanics.network import RodNetwork
from gridshell.mechanics.stations import Stations, rod_stations, station_positions

FitnessMeasure = Literal["node", "station"]
FITNESS_MEASURES: tuple[str, ...] = get_args(FitnessMeasure)

#: Largest station distance to the target, relative to R_eq, below which no rod loops.
LOOP_DISTANCE_REL = 0.05


def check_fitness_measure(measure: str) -> str:
    """Validate the name of a fitness measure."""
    if measure not in FITNESS_MEASURES:
        raise ValueError(f"unknown fitness measure {measure!r}; expected one of {FITNESS_MEASURES}")
    return measure


@dataclass(frozen=True)
class ShapeFit:
    """Fitness (eq. 22, both readings of R_eq) and distances to the target (m), over the nodes
    and over the stations (``station_*``: rest-length means and maximum)."""

    fitness: float
    fitness_printed_req: float
    mean_distance: float
    max_distance: float
    equivalent_radius: float
    station_fitness: float
    station_mean_distance: float
    station_max_distance: float

    @property
    def mean_distance_rel(self) -> float:
        return self.mean_distance / self.equivalent_radius

    @property
    def max_distance_rel(self) -> float:
        return self.max_distance / self.equivalent_radius

    @property
    def station_mean_distance_rel(self) -> float:
        return self.station_mean_distance / self.equivalent_radius

    @property
    def station_max_distance_rel(self) -> float:
        return self.station_max_distance / self.equivalent_radius

    @property
    def loop(self) -> bool:
        """A rod loop: some station farther than ``LOOP_DISTANCE_REL`` R_eq from the target."""
        return bool(self.station_max_distance_rel > LOOP_DISTANCE_REL)

    def measured(self, measure: str) -> float:
        """The eq. (22) fitness of ``measure``: ``"node"`` (the paper's) or ``"station"``."""
        return self.fitness if check_fitness_measure(measure) == "node" else self.station_fitness


def eq22_fitness(positions: np.ndarray, target, reading: str = "text") -> float:
    """Eq. (22): mean absolute residual Gamma over the nodes, divided by R_eq."""
    mean = _node_mean(np.asarray(positions, dtype=float), target)
    return mean / target.equivalent_radius(reading)


def _node_mean(positions: np.ndarray, target) -> float:
    """Mean |Gamma| over the nodes (Gamma's unit, see ``Target.residual``)."""
    return float(np.mean(np.abs(target.residual(positions))))


def station_fitness(
    positions: np.ndarray, target, network: RodNetwork, stations: Stations | None = None
) -> float:
    """Eq. (22) on ``stations`` of ``network`` (default :func:`rod_stations`) in the state
    ``positions`` (N, 3), m: the rest-length mean of |Gamma| / R_eq (text reading)."""
    stations = rod_stations(network) if stations is None else stations
    at = station_positions(network, np.asarray(positions, dtype=float), stations)
    return _station_mean(at, stations, target)


def _station_mean(at: np.ndarray, stations: Stations, target) -> float:
    return stations.mean(np.abs(target.residual(at))) / float(target.equivalent_radius("text"))


def shape_fit(positions: np.ndarray, target, network: RodNetwork) -> ShapeFit:
    """All fitness measures of node ``positions`` (N, 3) of ``network``, in m, against
    ``target``."""
    p = np.asarray(positions, dtype=float)
    stations = rod_stations(network)
    at = station_positions(network, p, stations)
    _, both = target.closest_points(np.concatenate([p, at]))  # one call: its overhead dominates
    dist, station_dist = both[: len(p)], both[len(p) :]
    radius = float(target.equivalent_radius("text"))
    node_mean = _node_mean(p, target)  # both readings of eq. (22) divide it
    return ShapeFit(
        fitness=node_mean / radius,
        fitness_printed_req=node_mean / target.equivalent_radius("printed"),
        mean_distance=float(np.mean(dist)),
        max_distance=float(np.max(dist)),
        equivalent_radius=radius,
        station_fitness=_station_mean(at, stations, target),
        station_mean_distance=stations.mean(station_dist),
        station_max_distance=float(np.max(station_dist)),
    )

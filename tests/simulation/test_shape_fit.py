"""Shape fit: the paper's node mean (eq. 22) kept as it is, the station measures beside it,
which do not move with the resolution, and the rod-loop flag."""

from types import SimpleNamespace

import numpy as np
import pytest

from gridshell.design.design import paper_design
from gridshell.mechanics.network import single_rod_network
from gridshell.mechanics.stations import STATIONS_PER_ROD_COUNT
from gridshell.simulation import LOOP_DISTANCE_REL, SimulationSettings, simulate
from gridshell.simulation.shape_fit import ShapeFit, eq22_fitness, shape_fit


def _plane_target(radius: float = 0.5):
    """Stand-in target: the plane x = 0, Gamma = x (m), distance |x|."""
    return SimpleNamespace(
        residual=lambda p: p[:, 0],
        closest_points=lambda p: (p * [0.0, 1.0, 1.0], np.abs(p[:, 0])),
        equivalent_radius=lambda reading="text": radius,
    )


def test_station_measures_are_rest_length_means_node_measures_node_means():
    """A straight rod from x = -1 to 2 m with 4 nodes against the plane x = 0: the node mean of
    |x| is over the 4 nodes; the station mean is the integral of |x| over the rod / 3 m = 5/6 m,
    to the trapezoid rule's error at the kink (below h²/4, h the station step)."""
    net = single_rod_network([-1.0, 0.0, 0.0], [2.0, 0.0, 0.0], 3)
    fit = shape_fit(net.rest_positions, _plane_target(), net)
    nodes = np.abs(net.rest_positions[:, 0])
    assert fit.fitness == pytest.approx(np.mean(nodes) / 0.5)
    assert fit.max_distance == pytest.approx(2.0) and fit.station_max_distance == pytest.approx(2)
    h = 3.0 / STATIONS_PER_ROD_COUNT  # one rod: STATIONS_PER_ROD_COUNT + 1 stations
    assert fit.station_mean_distance == pytest.approx(5.0 / 6.0, abs=h**2 / 4)
    assert fit.station_fitness == pytest.approx(fit.station_mean_distance / 0.5)


def test_the_node_fitness_is_eq22_exactly():
    design = paper_design("hemisphere")
    result = simulate(design, SimulationSettings(nodes_per_cell=2))
    assert result.fit.fitness == eq22_fitness(result.positions, design.target)


def test_the_station_fitness_barely_moves_with_the_resolution():
    """Table 2 hemisphere: the node mean at 4 edges per cell is off that at 32 by more than 2 %
    (its sampling bias); the station mean by less than 1 % (the shape's own error)."""
    design = paper_design("hemisphere")
    coarse, fine = (simulate(design, SimulationSettings(nodes_per_cell=k)).fit for k in (4, 32))
    assert abs(coarse.fitness / fine.fitness - 1) > 0.02
    assert abs(coarse.station_fitness / fine.station_fitness - 1) < 0.01
    assert fine.station_fitness == pytest.approx(fine.fitness, rel=0.02)
    assert coarse.measured("node") == coarse.fitness
    assert coarse.measured("station") == coarse.station_fitness
    with pytest.raises(ValueError, match="unknown fitness measure 'nodes'"):
        coarse.measured("nodes")


def test_a_rod_loop_is_a_station_farther_than_the_bound():
    def fit(max_distance):
        return ShapeFit(0.01, 0.01, 0.01, 0.02, 1.0, 0.01, 0.01, max_distance)

    assert not fit(LOOP_DISTANCE_REL).loop
    assert fit(LOOP_DISTANCE_REL * 1.001).loop
    assert fit(0.2).station_max_distance_rel == 0.2

"""Stations along the rods: the same at every resolution (also where an end stub merges at one
resolution only), exact on states linear in rest arc length, converging on curved ones, with
trapezoid weights that add up to the rod lengths."""

import numpy as np
import pytest

from gridshell.design.design import Design, paper_design
from gridshell.mechanics.network import gridshell_network, single_rod_network
from gridshell.mechanics.stations import (
    STATIONS_PER_ROD_COUNT,
    rod_lengths,
    rod_stations,
    station_count,
    station_positions,
)
from gridshell.surfaces import paper_target


@pytest.fixture(scope="module")
def layout():
    return paper_design("hemisphere").layout


def _rest_points(network, stations):
    """Rest positions of the stations: along each rod's straight rest line."""
    start, end = network.rod_rest_ends[stations.rod, 0], network.rod_rest_ends[stations.rod, 1]
    unit = (end - start) / np.linalg.norm(end - start, axis=1)[:, None]
    return start + stations.arc[:, None] * unit


@pytest.mark.parametrize("nodes_per_cell", [1, 2, 4, 16])
def test_stations_do_not_depend_on_the_resolution(layout, nodes_per_cell):
    net = gridshell_network(layout, nodes_per_cell)
    stations = rod_stations(net)
    reference = rod_stations(gridshell_network(layout, 32))
    np.testing.assert_allclose(stations.arc, reference.arc, atol=1e-14)
    np.testing.assert_allclose(stations.weights, reference.weights, atol=1e-14)
    count = STATIONS_PER_ROD_COUNT * len(layout.rods) + 1
    assert station_count(net) == count and len(stations) == count * len(layout.rods)
    per_rod = np.bincount(stations.rod, weights=stations.weights)
    np.testing.assert_allclose(per_rod, [rod.length for rod in layout.rods], rtol=1e-13)
    np.testing.assert_allclose(rod_lengths(net), [rod.length for rod in layout.rods], rtol=1e-13)


def test_an_affine_state_is_reproduced_exactly(layout):
    """A rotated, stretched and lifted flat grid is linear in rest arc length along every rod:
    the splines reproduce it at the stations."""
    net = gridshell_network(layout, 3)
    a = np.array([[0.8, -0.3, 0.1], [0.4, 0.9, -0.2], [0.05, 0.1, 1.0]])
    b = np.array([0.01, -0.02, 0.3])
    stations = rod_stations(net, 37)
    moved = station_positions(net, net.rest_positions @ a.T + b, stations)
    np.testing.assert_allclose(moved, _rest_points(net, stations) @ a.T + b, atol=1e-13)


def test_a_curved_state_converges_with_the_resolution(layout):
    """Nodes on a smooth surface z = f(x, y): the interpolated stations approach it as the grid
    is refined (natural end conditions: at least second order)."""

    def lift(points):
        x, y = points[:, 0], points[:, 1]
        return np.column_stack([x, y, 0.4 * np.cos(2.0 * x) * np.cos(1.5 * y)])

    errors = []
    for k in (2, 8):
        net = gridshell_network(layout, k)
        stations = rod_stations(net)
        moved = station_positions(net, lift(net.rest_positions), stations)
        errors.append(np.abs(moved - lift(_rest_points(net, stations))).max())
    assert errors[0] < 5e-4 and errors[1] < errors[0] / 12.0


def test_a_merged_end_stub_keeps_the_stations_at_the_rod_end():
    """Rod x3 ends 0.005 cells past its last crossing: merged into it at 4 edges per cell, not
    at 16. The stations are the same, and the first station sits on the merged crossing node,
    which stands for the rod end."""
    genes = np.array(paper_design("hemisphere").genes)
    genes[3] = np.arctan(1.0 / (1.0 + 0.005 / 2.0))
    design = Design(paper_target("hemisphere"), 5, genes)
    coarse, fine = gridshell_network(design.layout, 4), gridshell_network(design.layout, 16)
    assert coarse.merged_ends and not fine.merged_ends
    np.testing.assert_allclose(rod_stations(coarse).arc, rod_stations(fine).arc, atol=1e-14)
    np.testing.assert_allclose(rod_lengths(coarse), rod_lengths(fine), rtol=1e-14)
    state = coarse.rest_positions + np.array([0.0, 0.0, 0.1])
    stations = rod_stations(coarse, 9)
    at = station_positions(coarse, state, stations)
    first = np.flatnonzero(np.diff(np.concatenate([[-1], stations.rod])))
    ends = np.array([rod[0] for rod in coarse.rods])
    np.testing.assert_allclose(at[first], state[ends], atol=1e-14)
    merged = [r for r, rod in enumerate(coarse.rods) if rod[0] in coarse.crossing_nodes]
    assert merged  # the merged end is a crossing, yet the rod keeps its full length
    np.testing.assert_allclose(rod_lengths(coarse)[merged], rod_lengths(fine)[merged])


def test_the_station_mean_is_the_trapezoid_rule():
    """On one rod of 2 m the weights are h/2, h, ..., h/2 and the mean of a value linear in arc
    length is exact."""
    net = single_rod_network([0.0, 0.0, 0.0], [2.0, 0.0, 0.0], 4)
    stations = rod_stations(net, 5)
    np.testing.assert_allclose(stations.weights, [0.25, 0.5, 0.5, 0.5, 0.25])
    assert stations.mean(3.0 + stations.arc) == pytest.approx(4.0)


def test_bad_counts_and_shapes_are_refused(layout):
    net = gridshell_network(layout, 2)
    for bad in (1, 2.5, True):
        with pytest.raises(ValueError, match="stations per rod must be an integer >= 2"):
            rod_stations(net, bad)
    with pytest.raises(ValueError, match="positions have shape"):
        station_positions(net, np.zeros((3, 3)), rod_stations(net))

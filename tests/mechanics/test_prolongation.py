"""Prolongation of a coarse network's state onto a finer network of the same layout: exact where
it must be (crossings, rod ends, straight and planar states, same resolution), close to the fine
equilibrium otherwise, and careful with end stubs merged at one resolution only."""

import numpy as np
import pytest
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation

from gridshell.design.design import Design, paper_design
from gridshell.mechanics.network import gridshell_network
from gridshell.mechanics.prolongation import (
    check_same_layout,
    edges_per_cell,
    natural_splines,
    prolongate,
)
from gridshell.simulation import SimulationSettings, simulate
from gridshell.surfaces import paper_target


@pytest.fixture(scope="module")
def hemisphere():
    return paper_design("hemisphere")


@pytest.fixture(scope="module")
def coarse_equilibrium(hemisphere):
    result = simulate(hemisphere, SimulationSettings(nodes_per_cell=4))
    assert result.converged
    return result


def _rod_ends(network):
    return np.array([[rod[0], rod[-1]] for rod in network.rods])


def test_batched_splines_are_scipy_natural_splines():
    rng = np.random.default_rng(3)
    knots = [np.sort(rng.uniform(-1.0, 2.0, n)) for n in (2, 3, 7, 12)]
    values = [rng.standard_normal((len(k), 3)) for k in knots]
    at = [np.linspace(k[0], k[-1], 17) for k in knots]
    batched = natural_splines(knots, values, at)
    scipy = np.concatenate(
        [CubicSpline(k, v, bc_type="natural")(s) for k, v, s in zip(knots, values, at, strict=True)]
    )
    assert np.abs(batched - scipy).max() <= 1e-12


@pytest.mark.parametrize("joint", ["shared", "spring"])
def test_planar_and_straight_states_are_reproduced_exactly(hemisphere, joint):
    coarse = gridshell_network(hemisphere.layout, 2, joint=joint)
    fine = gridshell_network(hemisphere.layout, 7, joint=joint)
    assert not coarse.merged_ends and not fine.merged_ends
    rotation = Rotation.from_euler("xyz", [0.3, -0.8, 1.1]).as_matrix()
    stretch = np.diag([1.3, 0.7, 1.0])  # an affine map keeps every rod straight, the grid planar
    shift = np.array([0.1, -0.2, 0.05])
    moved = prolongate(coarse, coarse.rest_positions @ (rotation @ stretch).T + shift, fine)
    expected = fine.rest_positions @ (rotation @ stretch).T + shift
    assert np.abs(moved - expected).max() <= 1e-12
    flat = prolongate(coarse, coarse.rest_positions, fine)
    assert np.abs(flat - fine.rest_positions).max() <= 1e-12


def test_same_resolution_is_the_identity(coarse_equilibrium):
    network = coarse_equilibrium.network
    again = prolongate(network, coarse_equilibrium.positions, network)
    assert np.abs(again - coarse_equilibrium.positions).max() <= 1e-13


def test_crossings_and_rod_ends_are_mapped_exactly(hemisphere, coarse_equilibrium):
    coarse, x = coarse_equilibrium.network, coarse_equilibrium.positions
    fine = gridshell_network(hemisphere.layout, 16)
    moved = prolongate(coarse, x, fine)
    assert np.abs(moved[fine.crossing_nodes] - x[coarse.crossing_nodes]).max() <= 1e-13
    assert np.abs(moved[_rod_ends(fine)] - x[_rod_ends(coarse)]).max() <= 1e-13
    assert np.abs(moved[fine.fixed_nodes] - fine.fixed_final).max() <= 1e-13


def test_interpolation_adds_little_to_the_discretisation_error(hemisphere, coarse_equilibrium):
    """Against the fine equilibrium, the prolongated state is off by about as much as the coarse
    crossings are (a chord interpolation would add its sag between crossings)."""
    fine = simulate(hemisphere, SimulationSettings(nodes_per_cell=16))
    coarse, x = coarse_equilibrium.network, coarse_equilibrium.positions
    moved = prolongate(coarse, x, fine.network)
    crossing_error = np.linalg.norm(
        x[coarse.crossing_nodes] - fine.positions[fine.network.crossing_nodes], axis=1
    ).max()
    error = np.linalg.norm(moved - fine.positions, axis=1).max()
    assert error <= 1.25 * crossing_error
    assert error <= 1e-3  # m


def test_stub_merged_only_at_the_coarse_resolution():
    """Rods x3/y3 end 0.005 cells past their last crossing: x3's stub merges into the crossing at
    4 edges per cell, not at 16. The coarse crossing then sits at the rod end's final position,
    which the fine rod end must take exactly; the fine crossing stays within a stub of it."""
    genes = np.array(paper_design("hemisphere").genes)
    genes[3] = np.arctan(1.0 / (1.0 + 0.005 / 2.0))
    design = Design(paper_target("hemisphere"), 5, genes)
    coarse = simulate(design, SimulationSettings(nodes_per_cell=4))
    fine = gridshell_network(design.layout, 16)
    assert coarse.converged and coarse.network.merged_ends and not fine.merged_ends
    moved = prolongate(coarse.network, coarse.positions, fine)
    assert np.all(np.isfinite(moved))
    assert np.abs(moved[fine.fixed_nodes] - fine.fixed_final).max() <= 1e-13
    stub = 0.005 * design.layout.spacing[0]
    crossings = coarse.positions[coarse.network.crossing_nodes]
    assert np.linalg.norm(moved[fine.crossing_nodes] - crossings, axis=1).max() <= stub
    lengths = np.linalg.norm(moved[fine.edges[:, 1]] - moved[fine.edges[:, 0]], axis=1)
    assert lengths.min() > 0.0


@pytest.mark.parametrize("nodes_per_cell", [1, 3, 4, 16])
def test_edges_per_cell_reads_the_resolution(hemisphere, nodes_per_cell):
    assert edges_per_cell(gridshell_network(hemisphere.layout, nodes_per_cell)) == nodes_per_cell


def test_other_layouts_and_bad_shapes_are_rejected(hemisphere):
    coarse = gridshell_network(hemisphere.layout, 2)
    other = gridshell_network(paper_design("gaussian").layout, 4)
    with pytest.raises(ValueError, match="not two resolutions of one layout"):
        check_same_layout(coarse, other)
    with pytest.raises(ValueError, match="not two resolutions of one layout"):
        prolongate(
            coarse, coarse.rest_positions, gridshell_network(hemisphere.layout, 4, 0.05, "spring")
        )
    with pytest.raises(ValueError, match="shape"):
        prolongate(coarse, coarse.rest_positions[:-1], gridshell_network(hemisphere.layout, 4))
    with pytest.raises(ValueError, match="finite"):
        prolongate(coarse, np.full_like(coarse.rest_positions, np.nan), coarse)

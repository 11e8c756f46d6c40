"""Mirror-symmetry reduction: detected groups, and the same equilibrium as the full solve."""

import numpy as np
import pytest

from gridshell.design.design import paper_design
from gridshell.mechanics.centreline import CentrelineModel
from gridshell.mechanics.network import gridshell_network
from gridshell.mechanics.section import Section
from gridshell.mechanics.symmetry import symmetric_dofmap, symmetry_group
from gridshell.simulation import SimulationSettings, simulate


@pytest.mark.parametrize("name, order", [("hemisphere", 8), ("gaussian", 8), ("semi-ellipsoid", 4)])
def test_group_order(name, order):
    assert len(symmetry_group(gridshell_network(paper_design(name).layout, 2))) == order


def test_perturbed_network_has_no_symmetry():
    network = gridshell_network(paper_design("hemisphere").layout, 2)
    network.fixed_final[0, 0] += 1e-3  # one end moved: the mirrors no longer hold
    assert len(symmetry_group(network)) == 1


def test_dofmap_expands_to_symmetric_states():
    network = gridshell_network(paper_design("hemisphere").layout, 2)
    model = CentrelineModel(network, Section())
    group = symmetry_group(network)
    dofmap = symmetric_dofmap(network, model.free, group)
    assert dofmap.n_reduced * 6 < len(model.free)
    r = np.random.default_rng(0).standard_normal(dofmap.n_reduced)
    q = dofmap.expand(r, network.rest_positions.ravel().copy())
    x = q.reshape(-1, 3)
    for g, perm in group:
        assert np.allclose(x @ g.T, x[perm], atol=1e-12)
    assert np.allclose(dofmap.restrict(q), r)


@pytest.mark.parametrize("name", ["hemisphere", "paraboloid", "gaussian"])
def test_reduced_solve_equals_full_solve(name):
    design = paper_design(name)
    full = simulate(design, SimulationSettings(symmetry="none"))
    reduced = simulate(design)
    assert reduced.symmetry.startswith("8-fold") and full.symmetry == "none"
    assert np.abs(full.positions - reduced.positions).max() <= 1e-9
    assert reduced.stability.stable == full.stability.stable

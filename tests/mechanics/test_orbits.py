"""One element per mirror orbit: on symmetric states the same energy, gradient and Hessian on
the unknowns as all elements, a fraction of the elements, and all of them when a state is not
symmetric."""

import numpy as np
import pytest

from gridshell.design.design import paper_design
from gridshell.mechanics.centreline import CentrelineModel
from gridshell.mechanics.network import gridshell_network
from gridshell.mechanics.orbits import mirror_orbits
from gridshell.mechanics.section import Section
from gridshell.mechanics.subsymmetry import subgroups
from gridshell.mechanics.symmetry import symmetric_dofmap, symmetry_group
from gridshell.solvers.dofmap import DofMap


@pytest.fixture(scope="module")
def network():
    return gridshell_network(paper_design("hemisphere").layout, nodes_per_cell=4)


def _symmetric_state(model, seed):
    """A random state of the model's unknowns at half actuation (prescribed ends moved)."""
    q = model.with_prescribed(model.network.rest_positions.ravel().copy(), 0.5)
    r = model.dofs.restrict(q) + 0.02 * np.random.default_rng(seed).standard_normal(
        model.dofs.n_reduced
    )
    return model.dofs.expand(r, q)


def _on_unknowns(model, evaluation):
    energy, grad, blocks, assembler = evaluation
    hessian = assembler.system(blocks)
    return energy, model.dofs.reduce(grad), hessian.toarray()


@pytest.mark.parametrize("level", [0, 1, 3])
def test_orbits_give_the_energy_gradient_and_hessian_of_all_elements(network, level):
    """The full mirror group (8-fold) and two of its subgroups."""
    model = CentrelineModel(network, Section())
    group = subgroups(symmetry_group(network))[level]
    model.use_dofmap(symmetric_dofmap(network, model.free, group))
    q = _symmetric_state(model, level)
    orbits = mirror_orbits(network, model.dofs, model.n_dofs)
    assert orbits is not None and orbits.holds(q)
    assert len(orbits.edges) * len(group) < 2 * network.n_edges  # about 1/|G| of them
    assert orbits.edge_weights.sum() == network.n_edges
    assert orbits.stencil_weights.sum() == len(network.stencils)
    fast = _on_unknowns(model, model.solver_evaluate(q, True))
    full = _on_unknowns(model, (*model.evaluate(q, True), model.assembler))
    assert fast[0] == pytest.approx(full[0], rel=1e-12)
    scale = np.abs(full[1]).max()
    np.testing.assert_allclose(fast[1], full[1], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(fast[2], full[2], rtol=0, atol=1e-12 * np.abs(full[2]).max())
    energy, grad, blocks, _ = model.solver_evaluate(q, False)
    assert blocks is None and energy == fast[0]
    np.testing.assert_array_equal(model.dofs.reduce(grad), fast[1])


def test_a_state_its_mirrors_do_not_keep_is_evaluated_in_full(network):
    """Prescribed ends moved asymmetrically: the template breaks the symmetry, so every element
    is evaluated (the orbit sum would be another energy)."""
    model = CentrelineModel(network, Section())
    model.use_dofmap(symmetric_dofmap(network, model.free, symmetry_group(network)))
    q = _symmetric_state(model, 4)
    q[model.fixed[0]] += 1e-3
    assert not model._orbits.holds(q)
    energy, grad, _, assembler = model.solver_evaluate(q, True)
    expected = model.evaluate(q, True)
    assert assembler is model.assembler and energy == expected[0]
    np.testing.assert_array_equal(grad, expected[1])


def test_no_orbits_without_mirrors(network):
    model = CentrelineModel(network, Section())
    assert mirror_orbits(network, model.dofs, model.n_dofs) is None  # all free DOFs
    scaled = DofMap(
        model.free, np.arange(len(model.free)), np.full(len(model.free), 2.0), len(model.free)
    )
    assert mirror_orbits(network, scaled, model.n_dofs) is None
    model.use_dofmap(scaled)
    q = _symmetric_state(model, 5)
    assert model.solver_evaluate(q, False)[3] is model.assembler

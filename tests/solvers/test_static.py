"""Continuation: the Hessian product behind the tangent predictor, and the predictor itself."""

import numpy as np
import pytest

from gridshell.design.design import paper_design
from gridshell.mechanics.centreline import CentrelineModel
from gridshell.mechanics.network import gridshell_network
from gridshell.mechanics.section import Section
from gridshell.mechanics.symmetry import symmetric_dofmap, symmetry_group
from gridshell.simulation.simulate import SimulationSettings, simulate
from gridshell.solvers.static import StaticSettings


@pytest.mark.parametrize("reduced", [False, True], ids=["all free DOFs", "symmetry-reduced"])
def test_product_is_the_change_of_the_reduced_gradient(reduced):
    """S^T H v for a move v of the prescribed and free DOFs against a central difference of
    the gradient on the unknowns."""
    network = gridshell_network(paper_design("hemisphere").layout, nodes_per_cell=2)
    model = CentrelineModel(network, Section())
    if reduced:
        model.use_dofmap(symmetric_dofmap(network, model.free, symmetry_group(network)))
    q = model.with_prescribed(network.rest_positions.ravel().copy(), 0.3)
    q[2::3] += 0.02 * np.sin(np.arange(network.n_nodes))  # a bent state
    q = model.dofs.expand(model.dofs.restrict(q), q)  # ... in the range of the map
    v = model.with_prescribed(q, 0.4) - q
    v[model.dofs.full] += 1e-3 * model.dofs.coef * np.cos(model.dofs.reduced)
    _, _, blocks = model.evaluate(q, True)
    product = model.assembler.product(blocks, v)
    h = 1e-6

    def reduced_gradient(x):
        return model.dofs.reduce(model.evaluate(x, False)[1])

    expected = (reduced_gradient(q + h * v) - reduced_gradient(q - h * v)) / (2 * h)
    assert np.abs(product).max() > 0
    np.testing.assert_allclose(product, expected, rtol=0, atol=1e-5 * np.abs(expected).max())


@pytest.mark.parametrize("target", ["hemisphere", "paraboloid"])
def test_tangent_predictor_reaches_the_same_equilibrium_in_fewer_iterations(target):
    design = paper_design(target)
    plain = simulate(design, SimulationSettings(nodes_per_cell=8))
    tangent = simulate(
        design,
        SimulationSettings(nodes_per_cell=8, static=StaticSettings(tangent_predictor=True)),
    )
    assert plain.converged and tangent.converged and tangent.stability.stable
    np.testing.assert_allclose(tangent.positions, plain.positions, rtol=0, atol=1e-10)
    assert tangent.iterations < plain.iterations

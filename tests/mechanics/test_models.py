"""Assembled models: gradients and Hessians against finite differences, and the centreline
reduction against the full model with twist."""

import numpy as np
import pytest

from gridshell.design.design import paper_design
from gridshell.mechanics.centreline import CentrelineModel
from gridshell.mechanics.full import FullModel
from gridshell.mechanics.network import gridshell_network
from gridshell.mechanics.section import Section
from gridshell.simulation.simulate import SimulationSettings, force_tolerance, simulate
from gridshell.solvers.newton import NewtonSettings
from gridshell.solvers.objective import Potential
from gridshell.solvers.static import StaticSettings, solve_static


@pytest.fixture(scope="module")
def network():
    return gridshell_network(paper_design("hemisphere").layout, nodes_per_cell=2)


def _random_state(model, rng):
    q = model.with_prescribed(
        np.concatenate(
            [model.network.rest_positions.ravel(), np.zeros(model.n_dofs - model.n_position_dofs)]
        ),
        0.5,
    )
    q[model.free] += 0.01 * rng.standard_normal(len(model.free))
    return q


@pytest.mark.parametrize(
    "make",
    [
        lambda n: CentrelineModel(n, Section()),
        lambda n: FullModel(n, Section()),
        lambda n: FullModel(n, Section(radius_2=0.006)),
    ],
    ids=["centreline", "full isotropic", "full anisotropic"],
)
def test_assembled_gradient_and_hessian_match_finite_differences(network, make):
    model = make(network)
    rng = np.random.default_rng(1)
    q = _random_state(model, rng)
    model.commit(q)  # frames are transported from the state where derivatives are taken
    objective = Potential(model, q)
    x = q[model.free]
    _, grad, assemble = objective(x, True)
    hessian = assemble()  # the objective hands Newton its Hessian as a function
    u, v = rng.standard_normal((2, len(x)))

    def energy(y):
        return objective(y, False)[0]

    h = 1e-6
    assert (energy(x + h * u) - energy(x - h * u)) / (2 * h) == pytest.approx(grad @ u, rel=1e-6)
    # mixed second difference of the energy itself: u.H.v (the full model's gradient is exact
    # only at the transport base, so the Hessian is checked against the energy, not gradients)
    mixed = (
        energy(x + h * u + h * v)
        - energy(x + h * u - h * v)
        - energy(x - h * u + h * v)
        + energy(x - h * u - h * v)
    ) / (4 * h * h)
    assert mixed == pytest.approx(u @ (hessian @ v), rel=1e-5)


def test_full_and_centreline_models_agree():
    design = paper_design("hemisphere")
    centre = simulate(design, SimulationSettings(model="centreline", force_rtol=1e-9))
    full = simulate(design, SimulationSettings(model="full", force_rtol=1e-9))
    assert centre.converged and full.converged
    assert np.abs(centre.positions - full.positions).max() <= 1e-6
    assert full.energies["twist"] <= 1e-12 * full.energies["bend"]


def test_full_model_relaxes_an_initial_twist_to_the_centreline_equilibrium(network):
    """Start the full model with random twist angles: it must return to zero twist and the
    centreline shape, so the reduction is an attracting equilibrium, not an accident of
    starting at theta = 0."""
    section = Section()
    centre = simulate(
        paper_design("hemisphere"), SimulationSettings(nodes_per_cell=2, force_rtol=1e-9)
    )
    model = FullModel(network, section)
    q0 = np.concatenate([network.rest_positions.ravel(), np.zeros(network.n_edges)])
    q0[model.n_position_dofs :] = 0.3 * np.random.default_rng(2).standard_normal(network.n_edges)
    q0[model.n_position_dofs :][
        ~np.isin(np.arange(model.n_dofs), model.free)[model.n_position_dofs :]
    ] = 0.0
    bias = model.body_force(np.array([0, 0, section.density * section.area * 9.81]))
    newton = NewtonSettings(force_tol=force_tolerance(network, section, 1e-9))
    out = solve_static(model, q0, bias, StaticSettings(), newton)
    assert out.converged, out.reason
    assert np.abs(model.positions(out.q) - centre.positions).max() <= 1e-6
    assert model.energies(out.q)["twist"] <= 1e-12


def test_model_choice():
    assert (
        simulate(
            paper_design("hemisphere"), SimulationSettings(section=Section(radius_2=0.005))
        ).model
        == "full"
    )
    with pytest.raises(ValueError, match="isotropic"):
        simulate(
            paper_design("hemisphere"),
            SimulationSettings(model="centreline", section=Section(radius_2=0.005)),
        )

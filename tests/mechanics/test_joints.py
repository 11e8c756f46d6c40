"""Spring joints (paper section 3.2): kernel, network, models, and the three joint methods on the
Fig. 9 scene."""

import numpy as np
import pytest

from gridshell.design.design import paper_design
from gridshell.mechanics.centreline import CentrelineModel
from gridshell.mechanics.energies.spring import ZERO_REST_LENGTH, spring_batch, spring_constants
from gridshell.mechanics.full import FullModel
from gridshell.mechanics.joints import SpringJoints
from gridshell.mechanics.network import gridshell_network
from gridshell.mechanics.section import Section
from gridshell.simulation import SimulationSettings, simulate, simulate_network
from gridshell.simulation.comparison import node_distances
from gridshell.solvers.dynamic import DynamicSettings
from gridshell.studies.joint_methods import scene_layout, scene_network, shape_distance

SECTION = Section()
EI = SECTION.EI[0]


def _central_difference(fun, y, h):
    return np.array([(fun(y + h * e) - fun(y - h * e)) / (2 * h) for e in np.eye(y.size)])


def test_spring_kernel_matches_finite_differences():
    rng = np.random.default_rng(7)
    X = rng.normal(size=(4, 3))
    pairs = np.array([[0, 1], [2, 3], [3, 1]])
    k = rng.uniform(0.5, 2.0, size=3)

    def energy(y):
        return spring_batch(y.reshape(-1, 3), pairs, k, False)[0]

    def gradient(y):
        _, grads, _ = spring_batch(y.reshape(-1, 3), pairs, k, False)
        out = np.zeros(y.size)
        dofs = (3 * pairs[:, :, None] + np.arange(3)).reshape(len(pairs), 6)
        np.add.at(out, dofs, grads)
        return out

    y = X.ravel()
    e, _grads, hessians = spring_batch(X, pairs, k, True)
    d = X[pairs[:, 1]] - X[pairs[:, 0]]
    assert e == pytest.approx(0.5 * np.sum(k * np.sum(d * d, axis=1)), rel=1e-14)
    np.testing.assert_allclose(gradient(y), _central_difference(energy, y, 1e-6), atol=1e-7)
    dense = np.zeros((12, 12))
    for (a, b), h in zip(pairs, hessians, strict=True):
        idx = np.r_[3 * a : 3 * a + 3, 3 * b : 3 * b + 3]
        dense[np.ix_(idx, idx)] += h
    np.testing.assert_allclose(dense, _central_difference(gradient, y, 1e-6), atol=1e-7)


def test_spring_constant_uses_rest_distance_or_the_paper_floor():
    k = spring_constants(2.0, np.array([0.0, 1e-9, 0.5]))
    np.testing.assert_allclose(k, [2.0 / ZERO_REST_LENGTH, 2.0 / ZERO_REST_LENGTH, 4.0])


def test_spring_network_doubles_each_crossing_and_keeps_the_shared_one():
    layout = scene_layout()
    shared = gridshell_network(layout, 2)
    spring = gridshell_network(layout, 2, joint="spring")
    c = len(layout.crossings)
    assert shared.spring_pairs.shape == (0, 2) and len(shared.crossing_nodes) == c
    assert spring.n_nodes == shared.n_nodes + c and spring.spring_pairs.shape == (c, 2)
    assert sorted(spring.crossing_nodes) == sorted(spring.spring_pairs.ravel())
    a, b = spring.spring_pairs.T
    np.testing.assert_array_equal(spring.rest_positions[a], spring.rest_positions[b])
    rods = spring.node_rods()
    assert np.all(rods[:, 1] == -1)  # no node is shared by two rods
    assert np.all(rods[a, 0] != rods[b, 0])
    np.testing.assert_allclose(
        [spring.rest_lengths[spring.edge_rod == r].sum() for r in range(len(spring.rods))],
        [shared.rest_lengths[shared.edge_rod == r].sum() for r in range(len(shared.rods))],
    )


@pytest.mark.parametrize("model_class", [CentrelineModel, FullModel])
def test_models_add_the_spring_term_to_energy_gradient_and_hessian(model_class):
    net = gridshell_network(scene_layout(), 1, joint="spring")
    joints = SpringJoints(net, 1e-4 * EI)
    with_springs, rods_only = model_class(net, SECTION, joints), model_class(net, SECTION)
    rng = np.random.default_rng(3)
    q = np.zeros(rods_only.n_dofs)
    q[: rods_only.n_position_dofs] = net.rest_positions.ravel()
    q[rods_only.free] += 1e-3 * rng.normal(size=len(rods_only.free))
    e_s, g_s, h_s = joints.evaluate(q, True)
    e1, g1, _ = with_springs.evaluate(q, False)
    e0, g0, _ = rods_only.evaluate(q, False)
    assert e1 - e0 == pytest.approx(e_s, rel=1e-9) and e_s > 0
    np.testing.assert_allclose(g1 - g0, g_s, atol=1e-9 * np.abs(g_s).max())
    dense = np.zeros((rods_only.n_dofs,) * 2)
    for dofs, h in zip(joints.pair_dofs, h_s, strict=True):
        dense[np.ix_(dofs, dofs)] += h
    free = rods_only.free
    difference = with_springs.free_hessian(q) - rods_only.free_hessian(q)
    difference = difference.toarray() if hasattr(difference, "toarray") else difference
    np.testing.assert_allclose(difference, dense[np.ix_(free, free)], atol=1e-9 * np.abs(h_s).max())
    np.testing.assert_allclose(joints.force(q), -g_s)


def test_without_spring_hessian_the_rods_decouple():
    """Explicit springs leave the model block diagonal: one block per rod."""
    net = gridshell_network(scene_layout(), 1, joint="spring")
    model = CentrelineModel(net, SECTION)
    q = net.rest_positions.ravel().copy()
    rod_of_dof = np.repeat(net.node_rods()[:, 0], 3)[model.free]
    rows, cols = model.free_hessian(q).nonzero()
    assert np.all(rod_of_dof[rows] == rod_of_dof[cols])


def _fig9_run(method, k_s, nodes_per_cell=2, dt=1e-2):
    settings = SimulationSettings(
        solver="dynamic",
        joint=method,
        spring_stiffness=k_s,
        nodes_per_cell=nodes_per_cell,
        dynamic=DynamicSettings(dt=dt, max_dt_cuts=0),
    )
    return simulate_network(scene_network(nodes_per_cell, method), settings)


@pytest.fixture(scope="module")
def fig9_shared():
    return _fig9_run("shared", 10.0)


def test_implicit_spring_reaches_the_shared_node_shape(fig9_shared):
    """Acceptance: at a suitable k_s the implicit spring is within 1 mm of the shared node
    (up to the mirror twin the buckling picks)."""
    spring = _fig9_run("spring-implicit", 10.0)
    assert fig9_shared.converged and spring.converged, spring.reason
    assert spring.joint == "spring-implicit" and 0 < spring.joint_gap < 1e-4
    assert shape_distance(spring.network, spring.positions, fig9_shared) <= 1e-3
    assert spring.energies["spring"] > 0 and spring.stability.stable


def test_explicit_spring_fails_cleanly():
    result = _fig9_run("spring-explicit", 10.0)
    assert not result.converged and "blow-up" in result.reason
    assert result.joint == "spring-explicit"
    assert np.all(np.isfinite(result.positions)) and np.isfinite(result.residual)
    assert all(np.isfinite(v) for v in result.energies.values())


def test_implicit_spring_with_the_static_solver():
    design = paper_design("hemisphere")
    shared = simulate(design)
    spring = simulate(design, SimulationSettings(joint="spring-implicit"))
    assert spring.converged and spring.stability.stable and spring.joint_gap < 1e-4
    assert (
        node_distances(spring.network, spring.positions, shared.network, shared.positions).max()
        <= 1e-3
    )


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"joint": "glue"}, "'glue'"),
        ({"joint": "spring-explicit"}, "dynamic"),
        ({"joint": "spring-implicit", "spring_stiffness": 0.0}, "spring_stiffness"),
        ({"joint": "spring-implicit", "spring_stiffness": float("nan")}, "spring_stiffness"),
    ],
)
def test_bad_joint_settings_raise(kwargs, word):
    with pytest.raises(ValueError, match=word):
        SimulationSettings(**kwargs)


def test_bad_network_joint_and_mismatch_raise():
    with pytest.raises(ValueError, match="'glue'"):
        gridshell_network(scene_layout(), 1, joint="glue")
    with pytest.raises(ValueError, match="joint='spring'"):
        simulate_network(scene_network(1, "shared"), SimulationSettings(joint="spring-implicit"))
    with pytest.raises(ValueError, match="joint='shared'"):
        simulate_network(scene_network(1, "spring-implicit"), SimulationSettings())

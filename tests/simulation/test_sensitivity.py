"""Equilibrium sensitivities against central differences of re-solved equilibria.

Every gene of the Table 2 hemisphere and Gaussian at 4 and 32 edges per cell: the design is
re-solved at genes +- h by Newton from its own equilibrium (tight tolerance, same branch, same
network), and the differences of positions, eq. (22) over the nodes and over the stations, the
KS aggregates of the strains and of the station distances, the lowest node and a user function
must match the sensitivities to 1e-5 (relative). The step h = 1e-8 stays a tenth below the
nearest topology change and the nearest kink of eq. (22) of every gene (each test checks it):
at 32 edges per cell the nearest kink of the node mean is 2e-7 away, and the hemisphere's
theta_x2 is 1e-5 rad from a topology change (rod x2's stub gets an edge fewer; the last test
crosses it).
"""

import dataclasses

import numpy as np
import pytest

from gridshell.design.design import Design, paper_design
from gridshell.mechanics.stations import rod_stations, station_positions
from gridshell.simulation import (
    LOOP_DISTANCE_REL,
    LOOP_KS_RHO,
    SimulationSettings,
    equilibrium_sensitivity,
    ks_max,
    output_gradients,
    simulate,
    strain_ks,
)

STEP = 1e-8
TOLERANCE = 1e-5
CASES = [("hemisphere", 4), ("gaussian", 4), ("hemisphere", 32), ("gaussian", 32)]


def _settings(nodes_per_cell, **changes):
    return SimulationSettings(nodes_per_cell=nodes_per_cell, force_rtol=1e-10, **changes)


def _moved(design, i, step):
    genes = design.genes.copy()
    genes[i] += step
    return Design(design.target, design.n, genes)


def _resolve(design, settings, base, i, step):
    """The equilibrium at gene i + step, by Newton from ``base`` (same branch and network)."""
    result = simulate(_moved(design, i, step), settings, warm_start=base)
    assert result.converged and result.selection.startswith("warm start"), result.selection
    assert np.array_equal(result.network.edges, base.network.edges)
    return result


@pytest.fixture(scope="module", params=CASES, ids=lambda c: f"{c[0]}-{c[1]}")
def case(request):
    name, nodes_per_cell = request.param
    design, settings = paper_design(name), _settings(nodes_per_cell)
    base = simulate(design, settings)
    assert base.converged and base.stability.stable
    sensitivity = equilibrium_sensitivity(design, settings, base)
    outputs = output_gradients(sensitivity, design.target)
    pairs = [
        tuple(_resolve(design, settings, base, i, s * STEP) for s in (1, -1))
        for i in range(len(design.genes))
    ]
    return dict(design=design, base=base, sens=sensitivity, out=outputs, pairs=pairs)


def _difference(pair, of):
    return (of(pair[0]) - of(pair[1])) / (2 * STEP)


def _relative(fd, exact):
    return float(np.abs(fd - exact).max() / np.abs(exact).max())


def test_steps_stay_clear_of_topology_changes_and_kinks(case):
    sens, out = case["sens"], case["out"]
    assert np.all(sens.topology.margins >= 10 * STEP), sens.topology.events
    assert np.all(out.fitness_margin >= 10 * STEP), out.fitness_margin
    assert np.all(out.station_margin >= 10 * STEP), out.station_margin
    assert sens.definite and "mirror symmetry" in sens.unknowns


def test_positions_match_resolved_equilibria(case):
    for i, pair in enumerate(case["pairs"]):
        fd = _difference(pair, lambda r: r.positions)
        error = _relative(fd, case["sens"].dx_dp[..., i])
        assert error <= TOLERANCE, (case["design"].gene_names[i], error)


@pytest.mark.parametrize("measure", ["fitness", "station_fitness"])
def test_fitness_matches_resolved_equilibria(case, measure):
    out = case["out"]
    assert getattr(out, measure) == pytest.approx(getattr(case["base"].fit, measure), rel=1e-12)
    for i, pair in enumerate(case["pairs"]):
        fd = _difference(pair, lambda r: getattr(r.fit, measure))
        error = _relative(fd, getattr(out, f"d_{measure}")[i])
        assert error <= TOLERANCE, (case["design"].gene_names[i], error)


def test_strain_aggregate_and_lowest_node_match_resolved_equilibria(case):
    out, free = case["out"], case["base"].network.free_nodes
    assert out.max_strain == pytest.approx(case["base"].max_strain, rel=1e-12)
    assert out.max_strain <= out.strain_ks <= out.max_strain + np.log(2 * len(free)) / out.ks_rho
    for i, pair in enumerate(case["pairs"]):
        gene = case["design"].gene_names[i]
        fd_ks = _difference(pair, lambda r: strain_ks(r.strain, out.ks_rho)[0])
        assert _relative(fd_ks, out.d_strain_ks[i]) <= TOLERANCE, gene
        fd_heights = _difference(pair, lambda r: r.positions[:, 2])
        assert _relative(fd_heights, out.d_heights[:, i]) <= TOLERANCE, gene
        fd_z = _difference(pair, lambda r: r.positions[free, 2].min())
        scale = np.abs(out.d_heights[:, i]).max()  # a height like the others, so their scale
        assert abs(fd_z - out.d_z_min[i]) <= TOLERANCE * scale, gene


def test_loop_aggregate_matches_resolved_equilibria(case):
    """KS of the station distances over the rod-loop bound, against its value on the resolved
    equilibria (the same stations, differenced through the closest points)."""
    out, fit = case["out"], case["base"].fit
    bound = LOOP_DISTANCE_REL * fit.equivalent_radius
    largest = fit.station_max_distance / bound
    assert largest <= out.loop_ks <= largest + np.log(20000) / LOOP_KS_RHO

    def loop_ks(result):
        stations = rod_stations(result.network)
        at = station_positions(result.network, result.positions, stations)
        return ks_max(case["design"].target.closest_points(at)[1] / bound, LOOP_KS_RHO)[0]

    for i, pair in enumerate(case["pairs"]):
        fd = _difference(pair, loop_ks)
        assert _relative(fd, out.d_loop_ks[i]) <= TOLERANCE, case["design"].gene_names[i]


def test_gradient_of_a_function_given_as_a_callable(case):
    """J(x) = sum |x_n - c|^2 / 2 with c above the shell: dJ/dx = x - c."""
    centre = np.array([0.05, -0.02, 0.3])

    def J(x):
        return 0.5 * float(((x - centre) ** 2).sum())

    exact = case["sens"].gradient(lambda x: x - centre)
    for i, pair in enumerate(case["pairs"]):
        fd = _difference(pair, lambda r: J(r.positions))
        assert _relative(fd, exact[i]) <= TOLERANCE, case["design"].gene_names[i]


def test_reduced_and_full_solves_agree():
    design, settings = paper_design("hemisphere"), _settings(4)
    base = simulate(design, settings)
    reduced = equilibrium_sensitivity(design, settings, base)
    full = equilibrium_sensitivity(design, settings, base, reduce=False)
    assert full.unknowns == f"all {base.n_free} free DOFs"
    assert _relative(full.dq_dp, reduced.dq_dp) <= 1e-9


def test_spring_joints_match_resolved_equilibria():
    """Implicit spring joints: two nodes per crossing, no symmetry reduction."""
    design = paper_design("hemisphere")
    settings = _settings(4, joint="spring-implicit")
    base = simulate(design, settings)
    sensitivity = equilibrium_sensitivity(design, settings, base)
    assert sensitivity.unknowns.startswith("all")
    for i in range(len(design.genes)):
        pair = tuple(_resolve(design, settings, base, i, s * STEP) for s in (1, -1))
        fd = _difference(pair, lambda r: r.positions)
        assert _relative(fd, sensitivity.dx_dp[..., i]) <= TOLERANCE, design.gene_names[i]


def test_results_it_cannot_differentiate_are_refused():
    design, settings = paper_design("hemisphere"), _settings(4)
    base = simulate(design, settings)
    with pytest.raises(ValueError, match="did not converge"):
        equilibrium_sensitivity(design, settings, dataclasses.replace(base, converged=False))
    with pytest.raises(ValueError, match="centreline model"):
        equilibrium_sensitivity(design, dataclasses.replace(settings, model="full"), base)
    with pytest.raises(ValueError, match="nodes_per_cell=8"):
        equilibrium_sensitivity(design, dataclasses.replace(settings, nodes_per_cell=8), base)
    with pytest.raises(ValueError, match="not built from this layout"):
        equilibrium_sensitivity(paper_design("gaussian"), settings, base)
    moved = base.positions.copy()
    moved[base.network.free_nodes] += 1e-4 * np.random.default_rng(0).standard_normal(3)
    shaken = dataclasses.replace(base, positions=moved)
    with pytest.raises(ValueError, match="not an equilibrium"):
        equilibrium_sensitivity(design, settings, shaken)


def test_across_a_topology_change_the_equilibrium_jumps():
    """The hemisphere's theta_x2 at 32 edges per cell: within half its margin the derivative
    holds; two margins towards the event the network has changed and a central difference over
    it is off by far more than the tolerance."""
    design, settings = paper_design("hemisphere"), _settings(32)
    base = simulate(design, settings)
    sensitivity = equilibrium_sensitivity(design, settings, base)
    i = design.gene_names.index("theta_x2")
    margin = sensitivity.topology.margins[i]
    inside = tuple(_resolve(design, settings, base, i, s * 0.5 * margin) for s in (1, -1))
    fd = (inside[0].positions - inside[1].positions) / margin
    assert _relative(fd, sensitivity.dx_dp[..., i]) <= TOLERANCE
    jumped = [
        simulate(_moved(design, i, s * 2 * margin), settings, warm_start=base) for s in (1, -1)
    ]
    assert [r.network.n_nodes == base.network.n_nodes for r in jumped].count(False) == 1
    at_crossings = [r.positions[r.network.crossing_nodes] for r in jumped]  # in every network
    fd = (at_crossings[0] - at_crossings[1]) / (4 * margin)
    exact = sensitivity.dx_dp[base.network.crossing_nodes, :, i]
    assert _relative(fd, exact) > 100 * TOLERANCE

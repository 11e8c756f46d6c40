"""The local start: SLSQP at the search resolution from the area-based initial chromosome,
which breaks the rod-loop bound, to a valid design the optimiser starts from."""

from types import SimpleNamespace

import numpy as np
import pytest

from gridshell.design.genes import gene_names
from gridshell.design.initial_guess import initial_genes
from gridshell.io import read_dataset
from gridshell.optimize.cmaes import CMAESSettings
from gridshell.optimize.evaluation import OK, FitnessSettings, evaluate_genes
from gridshell.optimize.local import (
    GROUND_SCALE,
    STAGES,
    DesignPoints,
    Relaxation,
    continuation,
    first_point,
    local_start,
)
from gridshell.optimize.run import run_design
from gridshell.optimize.run_settings import gene_bounds
from gridshell.simulation import SimulationSettings
from gridshell.surfaces import paper_target

SEARCH = FitnessSettings(simulation=SimulationSettings(nodes_per_cell=2))
TARGET = paper_target("hemisphere")
LOWER, UPPER = gene_bounds(gene_names(5, TARGET.symmetric), SEARCH.constraints)
INITIAL = initial_genes(TARGET, 5)


@pytest.fixture(scope="module")
def started():
    return local_start(TARGET, 5, INITIAL, SEARCH, LOWER, UPPER, max_iterations=10)


def test_the_initial_chromosome_loops_and_the_local_start_is_valid(started):
    assert evaluate_genes(TARGET, 5, INITIAL, SEARCH).reason.startswith("rod loop")
    assert started.reason == OK and np.isfinite(started.fitness)
    again = evaluate_genes(TARGET, 5, started.genes, SEARCH)  # from scratch
    assert again.reason == OK and again.fitness == pytest.approx(started.fitness, rel=1e-9)
    assert np.all((started.genes >= LOWER) & (started.genes <= UPPER))
    assert started.n_simulations > 1 and started.simulation_time > 0


def test_the_local_start_is_deterministic(started):
    again = local_start(TARGET, 5, INITIAL, SEARCH, LOWER, UPPER, max_iterations=10)
    np.testing.assert_array_equal(again.genes, started.genes)
    assert again.n_simulations == started.n_simulations


def test_a_start_that_cannot_be_simulated_is_kept_with_its_reason():
    crossed = INITIAL.copy()
    crossed[[2, 3]] = crossed[[3, 2]]  # two rod angles swapped: GC5 fails
    outcome = local_start(TARGET, 5, crossed, SEARCH, LOWER, UPPER, max_iterations=10)
    np.testing.assert_array_equal(outcome.genes, crossed)
    assert outcome.fitness == np.inf and outcome.n_simulations == 0
    assert "not simulated" in outcome.reason


def test_a_run_scores_it_first_and_records_it(started, tmp_path):
    out = tmp_path / "run.nc"
    outcome = run_design(
        TARGET,
        5,
        "cmaes",
        seed=0,
        out=out,
        cmaes_settings=CMAESSettings(sigma0=0.1, max_evaluations=12),
        fitness_settings=SEARCH,
        local_start_iterations=10,
    )
    np.testing.assert_array_equal(outcome.local_start.genes, started.genes)
    history = read_dataset(out)
    first = history["genes"].values[0]  # the start (CMA-ES's mean), then the local start
    np.testing.assert_array_equal(first[0], np.clip(INITIAL, LOWER, UPPER))
    np.testing.assert_array_equal(first[1], started.genes)
    np.testing.assert_array_equal(history["local_start_genes"].values, started.genes)
    assert int(history["local_start_simulations"]) == started.n_simulations
    assert outcome.fitness <= started.fitness  # the start is among the search's designs
    search_and_final = outcome.optimizer_simulations + 1
    assert outcome.n_simulations == search_and_final + started.n_simulations
    assert "local_start_iterations" in history.attrs["settings"]


def _start(strain_ks=0.01, loop_ks=1.0, z_min=0.0):
    """The outputs :func:`continuation` reads of a start point."""
    return SimpleNamespace(strain_ks=strain_ks, loop_ks=loop_ks, z_min=z_min)


def test_the_continuation_tightens_what_the_start_breaks_to_the_true_limits():
    stages = continuation(_start(strain_ks=0.04, loop_ks=16.0, z_min=-0.2), 0.01, 41)
    assert len(stages) == STAGES
    assert [iterations for _, iterations in stages] == [10, 10, 10, 11]
    assert stages[-1][0] == Relaxation()
    strain = [r.strain for r, _ in stages]
    np.testing.assert_allclose(strain, 4.0 ** (1 - np.arange(1, STAGES + 1) / STAGES))
    np.testing.assert_allclose([r.loop for r, _ in stages], np.square(strain))
    np.testing.assert_allclose([r.depth for r, _ in stages], [0.15, 0.1, 0.05, 0.0])


def test_the_continuation_relaxes_only_what_the_start_breaks():
    stages = continuation(_start(strain_ks=0.005, loop_ks=3.0, z_min=0.1), 0.01, 8)
    assert all(r.strain == 1.0 and r.depth == 0.0 for r, _ in stages)
    assert stages[0][0].loop == pytest.approx(3.0**0.75)


def test_a_start_within_the_limits_or_without_gradients_is_not_relaxed():
    assert continuation(_start(), 0.01, 40) == [(Relaxation(), 40)]
    assert continuation(None, 0.01, 40) == [(Relaxation(), 40)]


def test_fewer_iterations_than_stages_give_one_stage_each():
    stages = continuation(_start(strain_ks=0.02), 0.01, 2)
    assert [iterations for _, iterations in stages] == [1, 1]
    assert stages[0][0].strain == pytest.approx(np.sqrt(2.0)) and stages[1][0] == Relaxation()


def test_a_relaxation_shifts_the_constraints_and_scales_their_gradients():
    points = DesignPoints(TARGET, 5, SEARCH, LOWER, UPPER)
    u = np.clip((INITIAL - LOWER) / (UPPER - LOWER), 0.0, 1.0)
    g = points(u)
    exact, d_exact = points.constraints(u), points.constraint_gradients(u)
    points.relaxation = Relaxation(strain=2.0, loop=5.0, depth=0.05)
    relaxed, d_relaxed = points.constraints(u), points.constraint_gradients(u)
    limit = SEARCH.strain_limit
    np.testing.assert_allclose(relaxed[0], (2 * limit - g.strain_ks) / (2 * limit))
    np.testing.assert_allclose(relaxed[1], (5.0 - g.loop_ks) / 5.0)
    np.testing.assert_allclose(relaxed[2], exact[2] + 0.05 / GROUND_SCALE)
    np.testing.assert_allclose(d_relaxed, d_exact / np.array([2.0, 5.0, 1.0])[:, None])
    assert exact[1] < 0 < relaxed[1]  # the start breaks the loop bound, not five times it


def test_a_first_point_on_a_topology_change_is_moved_off_it():
    """The 18-rod Gaussian's area-based chromosome has theta_x5 where a crossing appears."""
    target, n = paper_target("gaussian"), 9
    lower, upper = gene_bounds(gene_names(n, target.symmetric), SEARCH.constraints)
    u = np.clip((initial_genes(target, n) - lower) / (upper - lower), 0.0, 1.0)
    points = DesignPoints(target, n, SEARCH, lower, upper)
    assert points(u) is None and points.topology_change.gene == 5
    change = points.topology_change.change
    first, moved = first_point(points, u)
    assert first is not None and points.topology_change is None
    assert np.flatnonzero(moved != u).tolist() == [5]
    assert (moved[5] - u[5]) * points.span[5] == pytest.approx(-3.0 * change)

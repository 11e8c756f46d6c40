"""The local start: SLSQP at the search resolution from the area-based initial chromosome,
which breaks the rod-loop bound, to a valid design the optimiser starts from."""

import numpy as np
import pytest

from gridshell.design.genes import gene_names
from gridshell.design.initial_guess import initial_genes
from gridshell.io import read_dataset
from gridshell.optimize.cmaes import CMAESSettings
from gridshell.optimize.evaluation import OK, FitnessSettings, evaluate_genes
from gridshell.optimize.local import local_start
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

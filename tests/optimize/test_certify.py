"""Certification at the reference resolution: candidates, the SLSQP phase with exact
gradients, the recorded evaluations, and a run whose final design is valid where it is
reported."""

from dataclasses import replace

import numpy as np
import pytest

from gridshell.design.design import Design, paper_design
from gridshell.io import read_dataset
from gridshell.optimize.certify import CertifySettings, certify, distinct_best
from gridshell.optimize.cmaes import CMAESSettings
from gridshell.optimize.evaluation import OK, FitnessSettings, check_result
from gridshell.optimize.run import run_design
from gridshell.optimize.run_settings import gene_bounds
from gridshell.simulation import SimulationSettings, simulate

SEARCH = FitnessSettings(simulation=SimulationSettings(nodes_per_cell=2))
REFERENCE = SimulationSettings(nodes_per_cell=8, coarse_nodes_per_cell=2)
TABLE2 = paper_design("hemisphere")


def test_distinct_best_skips_repeats_and_infeasible():
    genes = np.array([[1.0, 2.0], [0.0, 0.0], [1.0, 2.0], [3.0, 3.0], [4.0, 4.0]])
    fitness = np.array([0.2, np.inf, 0.2, 0.1, 0.3])
    np.testing.assert_array_equal(
        distinct_best(genes, fitness, 3), [[3.0, 3.0], [1.0, 2.0], [4.0, 4.0]]
    )
    assert len(distinct_best(genes, np.full(5, np.inf), 3)) == 0


@pytest.mark.parametrize(
    "overrides, match",
    [
        ({"candidates": 0}, "candidates must be an integer >= 1"),
        ({"max_iterations": -1}, "max_iterations must be an integer >= 0"),
        ({"tolerance": 0.0}, "tolerance must lie in"),
    ],
)
def test_bad_settings_are_named(overrides, match):
    with pytest.raises(ValueError, match=match):
        CertifySettings(**overrides)


@pytest.fixture(scope="module")
def certified():
    """The Table 2 hemisphere and two perturbed copies as the 'search', certified at 8 edges
    per cell (nested from 2)."""
    lower, upper = gene_bounds(TABLE2.gene_names, SEARCH.constraints)
    rng = np.random.default_rng(0)
    genes = np.array([TABLE2.genes, *(TABLE2.genes + 0.01 * rng.standard_normal((2, 6)))])
    fitness = np.array([0.003, 0.004, 0.005])
    settings = CertifySettings(simulation=REFERENCE, candidates=2, max_iterations=30)
    return certify(TABLE2.target, 5, genes, fitness, SEARCH, lower, upper, settings)


def test_certified_design_is_valid_and_no_worse_than_the_candidates(certified):
    assert certified.valid and certified.n_candidates == 2
    assert len(certified.evaluated_genes) == certified.n_simulations
    assert certified.fitness == certified.evaluated_fitness.min()
    assert certified.fitness <= certified.evaluated_fitness[: certified.n_candidates].min()
    design = Design(TABLE2.target, 5, certified.genes)
    again = simulate(design, REFERENCE)  # the reference protocol, from scratch
    verdict = check_result(again, FitnessSettings(simulation=REFERENCE))
    assert verdict.reason == OK and verdict.fitness == certified.fitness


def test_local_phase_improves_on_the_table2_design(certified):
    """The paper's design is feasible but not optimal at the reference resolution: SLSQP
    with exact gradients lowers its fitness (by 16 % in 30 iterations at 8 edges per cell,
    restarted where it stopped early; steps that make a rod loop are refused)."""
    assert certified.fitness < 0.995 * certified.evaluated_fitness[0]
    assert any(reason.startswith("rod loop") for reason in certified.evaluated_reasons)


def test_run_records_the_certification(tmp_path):
    out = tmp_path / "design.nc"
    outcome = run_design(
        TABLE2.target,
        5,
        "cmaes",
        seed=0,
        out=out,
        fitness_settings=SEARCH,
        cmaes_settings=CMAESSettings(population_size=4, sigma0=0.02, max_evaluations=8),
        start="paper",
        certify=True,
        certify_settings=CertifySettings(simulation=REFERENCE, candidates=2, max_iterations=2),
    )
    c = outcome.certification
    assert outcome.fitness == c.fitness and outcome.reason == c.reason
    assert outcome.n_simulations == outcome.optimizer_simulations + c.n_simulations + 1
    assert outcome.reference_equivalent > c.n_simulations
    history = read_dataset(out)
    assert int(history.certify_nodes_per_cell) == 8
    assert history.certify_fitness.size == c.n_simulations
    np.testing.assert_array_equal(history.final_genes.values, c.genes)


def test_a_search_without_a_feasible_design_is_certified_from_its_nearest_designs():
    """From the area-based initial chromosome, 8 evaluations at 2 edges per cell find only
    looping designs; the certification starts from those nearest to validity."""
    outcome = run_design(
        TABLE2.target,
        5,
        "cmaes",
        seed=0,
        fitness_settings=SEARCH,
        cmaes_settings=CMAESSettings(population_size=4, sigma0=0.02, max_evaluations=8),
        certify=True,
        certify_settings=CertifySettings(simulation=REFERENCE, candidates=2, max_iterations=2),
    )
    assert not np.isfinite(outcome.optimizer_fitness)
    c = outcome.certification
    assert c is not None and c.n_candidates == 2 and c.n_simulations >= 2
    assert outcome.fitness == c.fitness and outcome.reason == c.reason


def test_feasibility_steps_bring_a_design_just_over_the_strain_limit_inside():
    """With the limit 2 % below the Table 2 hemisphere's largest strain at the reference, its
    design fails only on strain; without SLSQP, the Gauss-Newton feasibility steps on the
    linearised constraints end on a valid design nearby."""
    lower, upper = gene_bounds(TABLE2.gene_names, SEARCH.constraints)
    strain = simulate(TABLE2, REFERENCE).max_strain
    search = replace(SEARCH, strain_limit=0.98 * strain)
    settings = CertifySettings(simulation=REFERENCE, candidates=1, max_iterations=0)
    outcome = certify(
        TABLE2.target, 5, TABLE2.genes[None, :], np.array([0.003]), search, lower, upper, settings
    )
    assert outcome.evaluated_reasons[0].startswith("strain")
    assert outcome.valid and 1 < len(outcome.evaluated_fitness) <= 1 + settings.restoration_steps
    assert np.abs(outcome.genes - TABLE2.genes).max() < 0.05
    none = certify(
        TABLE2.target,
        5,
        TABLE2.genes[None, :],
        np.array([0.003]),
        search,
        lower,
        upper,
        replace(settings, restoration_steps=0),
    )
    assert not none.valid and len(none.evaluated_fitness) == 1

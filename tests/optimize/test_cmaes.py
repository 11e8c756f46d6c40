"""CMA-ES wrapper: cost against the paper's GA, infeasible designs, restarts, exact resume."""

import logging
import math
import pickle
from dataclasses import replace

import numpy as np
import pytest

from gridshell.optimize.cmaes import CMAES, CMAESSettings
from gridshell.optimize.ga import GASettings, GeneticAlgorithm

LOWER = np.array([1.0, 1.0, 0.0, 0.0, 0.0, 0.0])  # Table 1: radii in [1, 3], angles in [0, pi/2]
UPPER = np.array([3.0, 3.0, 0.5 * math.pi, 0.5 * math.pi, 0.5 * math.pi, 0.5 * math.pi])
OPTIMUM_U = np.array([0.25, 0.35, 0.3, 0.6, 0.55, 0.75])
INITIAL = LOWER + np.array([0.5, 0.5, 0.4, 0.5, 0.5, 0.5]) * (UPPER - LOWER)


def scaled(x):
    return (x - LOWER) / (UPPER - LOWER)


def feasible(u):
    """Gene 2 below gene 3, like theta_x2 < theta_x3."""
    return u[:, 2] < u[:, 3]


def sphere(x):
    u = scaled(x)
    return np.where(feasible(u), np.sum((u - OPTIMUM_U) ** 2, axis=1), np.inf)


def rosenbrock(x):
    u = scaled(x)
    z = 1.0 + 4.0 * (u - OPTIMUM_U)
    value = np.sum(100.0 * (z[:, 1:] - z[:, :-1] ** 2) ** 2 + (1.0 - z[:, :-1]) ** 2, axis=1)
    return np.where(feasible(u), value, np.inf)


def run(opt, fitness, target=-np.inf):
    """Run to the end; return all asked points and the evaluations needed to reach target."""
    asked, hit = [], None
    while not opt.stopped:
        x = opt.ask()
        asked.append(x)
        opt.tell(fitness(x))
        if hit is None and opt.best_f <= target:
            hit = opt.evaluations
    return np.concatenate(asked), hit


@pytest.mark.parametrize("fitness", [sphere, rosenbrock], ids=["sphere", "rosenbrock"])
def test_cmaes_needs_far_fewer_evaluations_than_the_paper_ga(fitness):
    ga = GeneticAlgorithm(LOWER, UPPER, GASettings.paper(), 3, INITIAL)
    run(ga, fitness)
    es = CMAES(LOWER, UPPER, CMAESSettings(max_evaluations=20_000), 3, INITIAL)
    _, cma_hit = run(es, fitness, target=ga.best_f)
    print(
        f"{fitness.__name__}: GA {ga.evaluations} evaluations to f={ga.best_f:.3g}, "
        f"CMA-ES {cma_hit} to the same value (best {es.best_f:.3g})"
    )
    assert cma_hit is not None, f"CMA-ES never reached the GA's {ga.best_f:.3g}"
    assert 10 * cma_hit <= ga.evaluations, f"GA {ga.evaluations} vs CMA-ES {cma_hit} evaluations"
    assert np.max(np.abs(scaled(es.best_x) - OPTIMUM_U)) < 1e-3


def test_infeasible_points_are_ranked_behind_and_the_constrained_optimum_is_found():
    def constrained(x):
        u = scaled(x)
        target = np.array([0.5, 0.5, 0.6, 0.4, 0.5, 0.5])  # violates u2 < u3
        return np.where(feasible(u), np.sum((u - target) ** 2, axis=1), np.inf)

    es = CMAES(LOWER, UPPER, CMAESSettings(), 0, INITIAL)
    x, _ = run(es, constrained)
    assert np.mean(np.isinf(constrained(x))) > 0.2  # much of the sampling was infeasible
    assert es.best_f == pytest.approx(0.02, abs=1e-4)  # projection onto u2 = u3 = 0.5
    assert np.allclose(scaled(es.best_x)[2:4], 0.5, atol=0.01)


def test_an_entirely_infeasible_generation_does_not_stop_the_run():
    es = CMAES(LOWER, UPPER, CMAESSettings(restarts=0), 1, INITIAL)
    for generation in range(20):
        x = es.ask()
        es.tell(np.full(len(x), np.inf) if generation in (5, 6, 7) else sphere(x))
        assert not es.stopped, es.stop_reason
    run(es, sphere)
    assert es.best_f < 1e-8


def test_nothing_feasible_ends_each_run_as_flat_fitness():
    es = CMAES(LOWER, UPPER, CMAESSettings(restarts=1), 1, INITIAL)
    run(es, lambda x: np.full(len(x), np.inf))
    assert es.restarts_done == 1 and es.generation == 1  # one flat generation per run
    assert es.stop_reason.split("=")[0] in ("tolfun", "tolflatfitness")
    assert es.best_x is None and es.best_f == np.inf


def test_restarts_double_the_population_and_are_logged(caplog):
    settings = CMAESSettings(restarts=2, tolx=1e-3, tolfun=1e-6, max_evaluations=5000)
    es = CMAES(LOWER, UPPER, settings, 2, INITIAL)
    sizes = []
    with caplog.at_level(logging.INFO, logger="gridshell.optimize.cmaes"):
        while not es.stopped:
            x = es.ask()
            sizes.append(len(x))
            es.tell(sphere(x))
    lam = 2 * (4 + int(3 * math.log(6)))  # twice cma's default
    assert sorted(set(sizes)) == [lam, 2 * lam, 4 * lam] and sizes == sorted(sizes)
    assert es.restarts_done == 2 and es.stop_reason.endswith("(after 2 restarts)")
    assert es.evaluations == sum(sizes) and es.generation == len(sizes) - 1
    restarts = [r.getMessage() for r in caplog.records if r.levelno == logging.INFO]
    assert len(restarts) == 2
    assert restarts[0].startswith("CMA-ES restart 1 of 2 after generation")
    assert f"population {2 * lam}, from the best point" in restarts[0]


def test_budget_is_respected_up_to_one_population():
    es = CMAES(LOWER, UPPER, CMAESSettings(max_evaluations=200), 0, INITIAL)
    run(es, rosenbrock)
    assert 200 <= es.evaluations < 200 + es.population_size
    assert es.stop_reason == "maxfevals=200 (after 0 restarts)"


def test_same_seed_identical_seed_zero_works_and_global_state_untouched():
    before = np.random.get_state()[1].copy()  # noqa: NPY002 (the legacy global state is what must stay untouched)
    x0, _ = run(CMAES(LOWER, UPPER, CMAESSettings(), 0, INITIAL), sphere)
    x0_again, _ = run(CMAES(LOWER, UPPER, CMAESSettings(), 0, INITIAL), sphere)
    x1, _ = run(CMAES(LOWER, UPPER, CMAESSettings(), 1, INITIAL), sphere)
    assert np.array_equal(x0, x0_again)
    assert x0.shape != x1.shape or not np.array_equal(x0, x1)
    assert np.array_equal(np.random.get_state()[1], before)  # noqa: NPY002


def test_first_mean_is_the_scaled_initial_chromosome():
    es = CMAES(LOWER, UPPER, CMAESSettings(population_size=400), 0, INITIAL)
    x = es.ask()
    assert np.all((x >= LOWER) & (x <= UPPER))
    assert np.allclose(np.mean(scaled(x), axis=0), scaled(INITIAL), atol=0.05)


def test_initial_chromosome_is_scored_first_so_the_best_never_gets_worse():
    es = CMAES(LOWER, UPPER, CMAESSettings(), 0, INITIAL)
    assert np.allclose(es.ask()[0], INITIAL)
    es.tell(np.r_[0.5, np.full(es.population_size - 1, 9.0)])
    assert es.best_f == 0.5 and np.allclose(es.best_x, INITIAL)


def test_further_initial_chromosomes_are_scored_in_the_first_generation_only():
    """The first initial chromosome is the mean; the others are asked at once beside it."""
    other = LOWER + 0.3 * (UPPER - LOWER)
    es = CMAES(LOWER, UPPER, CMAESSettings(population_size=400), 0, np.vstack([INITIAL, other]))
    x = es.ask()
    np.testing.assert_allclose(x[:2], [INITIAL, other])
    assert np.allclose(np.mean(scaled(x), axis=0), scaled(INITIAL), atol=0.05)
    es.tell(np.r_[9.0, 0.5, np.full(es.population_size - 2, 9.0)])
    assert es.best_f == 0.5 and np.allclose(es.best_x, other)
    assert not np.any(np.all(np.isclose(es.ask(), other), axis=1))


@pytest.mark.parametrize("stop_after", [-1, 0, 7, 73, 74, 190])
def test_resume_from_state_is_bit_identical_across_restarts(stop_after):
    settings = CMAESSettings(restarts=2, tolx=1e-2, tolfun=1e-4, max_evaluations=6000)
    reference = CMAES(LOWER, UPPER, settings, 4, INITIAL)
    x_ref, _ = run(reference, rosenbrock)
    assert reference.restarts_done == 2 and reference.generation > stop_after

    first = CMAES(LOWER, UPPER, settings, 4, INITIAL)
    asked = []
    while first.generation < stop_after:
        asked.append(first.ask())
        first.tell(rosenbrock(asked[-1]))
    resumed = CMAES.from_state(pickle.loads(pickle.dumps(first.get_state())))
    x_rest, _ = run(resumed, rosenbrock)
    assert np.array_equal(np.concatenate([*asked, x_rest]), x_ref)
    assert resumed.stop_reason == reference.stop_reason
    assert resumed.evaluations == reference.evaluations
    assert np.array_equal(resumed.best_x, reference.best_x) and resumed.best_f == reference.best_f


@pytest.mark.parametrize(
    "field, value",
    [
        ("sigma0", 0.0),
        ("sigma0", 2.0),
        ("population_size", 1),
        ("max_evaluations", 0),
        ("restarts", -1),
        ("tolfun", -1.0),
        ("restart_from", "random"),
    ],
)
def test_bad_settings_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        replace(CMAESSettings(), **{field: value})


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="lower must be < upper"):
        CMAES(UPPER, LOWER, CMAESSettings(), 0, INITIAL)
    with pytest.raises(ValueError, match="3 initial chromosomes exceed the population of 2"):
        CMAES(LOWER, UPPER, CMAESSettings(population_size=2), 0, np.vstack([INITIAL] * 3))
    with pytest.raises(ValueError, match="outside the bounds"):
        CMAES(LOWER, UPPER, CMAESSettings(), 0, UPPER + 1)
    with pytest.raises(ValueError, match="seed"):
        CMAES(LOWER, UPPER, CMAESSettings(), 1.5, INITIAL)
    es = CMAES(LOWER, UPPER, CMAESSettings(), 0, INITIAL)
    with pytest.raises(ValueError, match="fitness values"):
        es.tell(np.zeros(es.population_size + 1))

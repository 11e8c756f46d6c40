"""Genetic algorithm: MATLAB operators, stopping rules, reproducibility and exact resume."""

import math
import pickle
from dataclasses import replace

import numpy as np
import pytest

from gridshell.optimize.ga import GASettings, GeneticAlgorithm
from gridshell.optimize.ga_operators import (
    MIN_STEP,
    adaptive_feasible_mutation,
    heuristic_crossover,
    rank_expectation,
    stall_change,
    stochastic_uniform,
)

HALF_PI = 0.5 * math.pi


def problem(d: int):
    """Table 1 style bounds (radii in [1, 3], angles in [0, pi/2]) and a shifted sphere in
    scaled genes, +inf unless gene 2 < gene 3 (like theta_x2 < theta_x3)."""
    radii = 2 if d == 6 else 4
    lower = np.array([1.0] * radii + [0.0] * (d - radii))
    upper = np.array([3.0] * radii + [HALF_PI] * (d - radii))
    optimum_u = np.linspace(0.25, 0.75, d)
    optimum_u[2], optimum_u[3] = 0.3, 0.6
    optimum = lower + optimum_u * (upper - lower)

    def fitness(x):
        u = (x - lower) / (upper - lower)
        value = np.sum((u - optimum_u) ** 2, axis=1)
        return np.where(u[:, 2] < u[:, 3], value, np.inf)

    initial = lower + np.array([0.5] * d) * (upper - lower)
    initial[2] = lower[2] + 0.4 * (upper[2] - lower[2])
    return lower, upper, optimum, fitness, initial


def run(opt, fitness):
    """Run to the end; return every asked population and its scores."""
    asked, told = [], []
    while not opt.stopped:
        x = opt.ask()
        f = fitness(x)
        asked.append(x)
        told.append(f)
        opt.tell(f)
    return np.concatenate(asked), np.concatenate(told)


# --- settings ----------------------------------------------------------------------------


def test_paper_child_counts_are_25_309_166():
    s = GASettings.paper()
    assert (s.elite_count, s.crossover_count, s.mutation_count) == (25, 309, 166)
    assert s.parent_count == 2 * 309 + 166
    assert (s.population_size, s.max_generations, s.crossover_ratio) == (500, 150, 1.4)


def test_default_is_smaller_and_consistent():
    s = GASettings.default()
    assert s.population_size < GASettings.paper().population_size
    assert s.max_generations < GASettings.paper().max_generations
    assert s.elite_count + s.crossover_count + s.mutation_count == s.population_size


@pytest.mark.parametrize(
    "field, value",
    [
        ("population_size", 1),
        ("population_size", 10.0),
        ("elite_fraction", 1.0),
        ("elite_fraction", -0.1),
        ("crossover_fraction", 1.5),
        ("crossover_ratio", 0.0),
        ("max_generations", 0),
        ("max_stall_generations", True),
        ("function_tolerance", -1e-6),
        ("initial_spread", 0.0),
        ("stall_test", "total"),
    ],
)
def test_bad_settings_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        GASettings(**{field: value})


# --- operators ---------------------------------------------------------------------------


def test_rank_expectation_sums_to_parent_count_and_decreases_with_rank():
    scores = np.array([3.0, np.inf, 0.5, 2.0, np.inf, 1.0])
    e = rank_expectation(scores, 784)
    assert e.sum() == pytest.approx(784)
    ordered = e[np.argsort(scores, kind="stable")]
    assert np.all(np.diff(ordered) < 0)
    assert np.allclose(ordered / ordered[0], 1 / np.sqrt(np.arange(1, 7)))
    assert set(np.argsort(e)[:2]) == {1, 4}  # infeasible individuals get the least


def test_stochastic_uniform_selects_floor_or_ceil_of_expectation():
    rng = np.random.default_rng(1)
    for n_parents in (7, 784):
        e = rank_expectation(rng.permutation(50).astype(float), n_parents)
        for _ in range(20):
            counts = np.bincount(stochastic_uniform(e, n_parents, rng), minlength=50)
            assert counts.sum() == n_parents
            assert np.all((counts == np.floor(e)) | (counts == np.ceil(e)))


def test_heuristic_crossover_moves_past_the_better_parent():
    rng = np.random.default_rng(0)
    lower, upper = np.zeros(3), np.full(3, 10.0)
    a = np.array([[4.0, 4.0, 4.0], [5.0, 5.0, 5.0]])
    b = np.array([[5.0, 5.0, 5.0], [4.0, 6.0, 5.0]])
    child = heuristic_crossover(
        a, b, np.array([1.0, 2.0]), np.array([2.0, 1.0]), 1.4, lower, upper, rng
    )
    assert np.allclose(child[0], b[0] + 1.4 * (a[0] - b[0]))  # a better
    assert np.allclose(child[1], a[1] + 1.4 * (b[1] - a[1]))  # b better
    assert np.allclose(child[0], [3.6, 3.6, 3.6])


def test_heuristic_crossover_outside_bounds_falls_back_to_the_segment():
    rng = np.random.default_rng(0)
    lower, upper = np.zeros(2), np.ones(2)
    better = np.array([[0.9, 0.5]] * 50)
    worse = np.array([[0.1, 0.5]] * 50)  # 0.1 + 1.4 * 0.8 = 1.22 > 1
    child = heuristic_crossover(better, worse, np.zeros(50), np.ones(50), 1.4, lower, upper, rng)
    alpha = (child[:, 0] - 0.1) / 0.8
    assert np.all((alpha >= 0) & (alpha <= 1))
    assert np.allclose(child[:, 1], 0.5)
    assert np.std(alpha) > 0.1  # alpha ~ U(0, 1), drawn per child


@pytest.mark.parametrize("step", [1.0, 0.25, 1 / 16, 1e-4, MIN_STEP])
def test_mutation_children_stay_in_bounds_and_move(step):
    rng = np.random.default_rng(3)
    lower, upper = np.array([1.0, 1.0, 0.0, 0.0]), np.array([3.0, 3.0, HALF_PI, HALF_PI])
    corners = lower + np.array([[0, 0, 0, 0], [1, 1, 1, 1], [0, 1, 0, 1]]) * (upper - lower)
    inside = lower + rng.random((200, 4)) * (upper - lower)
    parents = np.vstack([corners, inside, np.repeat(corners, 20, axis=0)])
    child = adaptive_feasible_mutation(parents, step, lower, upper, rng)
    assert np.all((child >= lower) & (child <= upper))
    assert np.all(np.any(child != parents, axis=1))
    scaled_move = np.abs(child - parents) / (upper - lower)
    assert np.max(scaled_move) <= math.sqrt(step) * (1 + 1e-9)  # poll entries <= 1/sqrt(step)


def test_elites_survive_unchanged():
    lower, upper, _, fitness, initial = problem(6)
    s = GASettings.default()
    opt = GeneticAlgorithm(lower, upper, s, 4, initial)
    for _ in range(3):
        x = opt.ask()
        f = fitness(x)
        opt.tell(f)
        elites = x[np.argsort(f, kind="stable")[: s.elite_count]]
        assert np.array_equal(opt.ask()[: s.elite_count], elites)


def test_mutation_step_grows_by_4_after_improvement_and_shrinks_by_4_otherwise():
    lower, upper, _, fitness, initial = problem(6)
    opt = GeneticAlgorithm(lower, upper, GASettings.default(), 2, initial)
    steps = {}
    while not opt.stopped:
        steps[opt.generation + 1] = opt.mutation_step
        opt.tell(fitness(opt.ask()))
    best = opt.best_history
    assert steps[1] == steps[2] == 1.0
    improved = {g: best[g - 1] < best[g - 2] for g in range(3, len(steps))}
    for g, up in improved.items():
        expected = min(1.0, 4 * steps[g - 1]) if up else max(MIN_STEP, steps[g - 1] / 4)
        assert steps[g] == expected
    assert any(improved.values()) and not all(improved.values())
    assert min(steps.values()) < 1.0


def test_initial_population_starts_with_the_initial_chromosomes():
    lower, upper, _, _, initial = problem(6)
    starts = np.vstack([initial, lower])
    for spread in (0.05, None):
        s = replace(GASettings.default(), initial_spread=spread)
        x = GeneticAlgorithm(lower, upper, s, 0, starts).ask()
        assert np.array_equal(x[:2], starts)
        assert np.all((x >= lower) & (x <= upper))
    near = GeneticAlgorithm(lower, upper, GASettings.default(), 0, initial).ask()
    uniform = GeneticAlgorithm(lower, upper, GASettings.paper(), 0, initial).ask()
    spread_near = np.std((near - lower) / (upper - lower), axis=0)
    spread_uniform = np.std((uniform - lower) / (upper - lower), axis=0)
    assert np.all(spread_near < 0.1) and np.all(spread_uniform > 0.2)


# --- stopping ----------------------------------------------------------------------------


def test_stall_measures_match_matlab_formulas():
    best = np.array([9.0, 4.0, 3.0, 2.5, 2.0])  # generations 1..5
    assert stall_change(best, 5, "average_change") == np.inf  # needs G > W
    assert stall_change(best, 4, "average_change") == pytest.approx(abs(4.0 - 2.0) / (4 * 2.0))
    relative = np.abs(np.diff(best)) / (best[:-1] + 1)
    weighted = np.sum(relative * np.array([1 / 8, 1 / 4, 1 / 2, 1])) / 4
    assert stall_change(best, 4, "geometric_weighted") == pytest.approx(weighted)
    assert stall_change(np.array([np.inf] * 6), 4, "average_change") == np.inf


@pytest.mark.parametrize("test", ["average_change", "geometric_weighted"])
def test_constant_fitness_stalls_at_generation_window_plus_one(test):
    lower, upper, _, _, initial = problem(6)
    s = replace(GASettings.paper(), population_size=40, stall_test=test)
    opt = GeneticAlgorithm(lower, upper, s, 0, initial)
    run(opt, lambda x: np.ones(len(x)))
    assert opt.generation == s.max_stall_generations + 1
    assert opt.stop_reason.startswith("stall:")


def test_all_infeasible_continues_to_max_generations():
    lower, upper, _, _, initial = problem(6)
    s = replace(GASettings.default(), max_generations=40, max_stall_generations=5)
    opt = GeneticAlgorithm(lower, upper, s, 0, initial)
    run(opt, lambda x: np.full(len(x), np.inf))
    assert opt.generation == 40 and opt.stop_reason.startswith("max_generations:")
    assert opt.best_f == np.inf


@pytest.mark.parametrize("d", [6, 12])
def test_paper_settings_stop_for_a_matlab_reason_near_the_optimum(d):
    lower, upper, optimum, fitness, initial = problem(d)
    opt = GeneticAlgorithm(lower, upper, GASettings.paper(), 7, initial)
    _, f = run(opt, fitness)
    assert 51 <= opt.generation <= 150
    assert opt.stop_reason.split(":")[0] in ("stall", "max_generations")
    assert np.any(np.isinf(f))  # the feasible region was probed
    assert opt.evaluations == 500 * (opt.generation + 1) == f.size
    assert np.max(np.abs(opt.best_x - optimum) / (upper - lower)) < 5e-3
    assert opt.best_f < 1e-4


def test_function_that_keeps_improving_runs_to_max_generations():
    lower, upper, _, fitness, initial = problem(6)
    opt = GeneticAlgorithm(lower, upper, GASettings.paper(), 7, initial)
    run(opt, lambda x: np.log(fitness(x) + 1e-300))
    assert opt.generation == 150
    assert opt.stop_reason == "max_generations: reached 150 generations"
    assert opt.evaluations == 75_500


# --- reproducibility and resume ----------------------------------------------------------


def test_same_seed_gives_identical_run_and_other_seed_differs():
    lower, upper, _, fitness, initial = problem(6)
    s = GASettings.default()
    x1, f1 = run(GeneticAlgorithm(lower, upper, s, 11, initial), fitness)
    x2, f2 = run(GeneticAlgorithm(lower, upper, s, 11, initial), fitness)
    x3, _ = run(GeneticAlgorithm(lower, upper, s, 12, initial), fitness)
    assert np.array_equal(x1, x2) and np.array_equal(f1, f2)
    assert x1.shape != x3.shape or not np.array_equal(x1, x3)


@pytest.mark.parametrize("stop_after", [-1, 0, 3, 25])
def test_resume_from_state_is_bit_identical(stop_after):
    lower, upper, _, fitness, initial = problem(6)
    s = GASettings.default()
    reference = GeneticAlgorithm(lower, upper, s, 5, initial)
    x_ref, _f_ref = run(reference, fitness)

    first = GeneticAlgorithm(lower, upper, s, 5, initial)
    asked = []
    while first.generation < stop_after:
        asked.append(first.ask())
        first.tell(fitness(asked[-1]))
    resumed = GeneticAlgorithm.from_state(pickle.loads(pickle.dumps(first.get_state())))
    x_rest, _ = run(resumed, fitness)
    x_all = np.concatenate([*asked, x_rest])
    assert np.array_equal(x_all, x_ref)
    assert resumed.stop_reason == reference.stop_reason
    assert resumed.generation == reference.generation
    assert np.array_equal(resumed.best_x, reference.best_x) and resumed.best_f == reference.best_f
    assert np.array_equal(resumed.best_history, reference.best_history)


def test_state_is_a_snapshot():
    lower, upper, _, fitness, initial = problem(6)
    opt = GeneticAlgorithm(lower, upper, GASettings.default(), 5, initial)
    state = opt.get_state()
    population = state["population"].copy()
    opt.tell(fitness(opt.ask()))
    assert np.array_equal(state["population"], population) and state["generation"] == -1


# --- validation --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "lower, upper, initial, message",
    [
        ([0.0, 1.0], [1.0, 1.0], None, "lower must be < upper"),
        ([0.0, -np.inf], [1.0, 1.0], None, "finite"),
        ([0.0, 0.0], [1.0, 1.0, 1.0], None, "equal length"),
        ([0.0, 0.0], [1.0, 1.0], [0.5, 1.5], "outside the bounds at gene 1"),
        ([0.0, 0.0], [1.0, 1.0], [0.5, 0.5, 0.5], "shape"),
        ([0.0, 0.0], [1.0, 1.0], [0.5, np.nan], "finite"),
    ],
)
def test_bad_inputs_raise(lower, upper, initial, message):
    with pytest.raises(ValueError, match=message):
        GeneticAlgorithm(lower, upper, GASettings.default(), 0, initial)


def test_bad_seed_settings_and_scores_raise():
    lower, upper = np.zeros(2), np.ones(2)
    with pytest.raises(ValueError, match="seed"):
        GeneticAlgorithm(lower, upper, GASettings.default(), -1)
    with pytest.raises(ValueError, match="settings"):
        GeneticAlgorithm(lower, upper, {"population_size": 60}, 0)
    with pytest.raises(ValueError, match="exceed population_size"):
        GeneticAlgorithm(
            lower, upper, replace(GASettings.default(), population_size=2), 0, np.full((3, 2), 0.5)
        )
    opt = GeneticAlgorithm(lower, upper, GASettings.default(), 0)
    with pytest.raises(ValueError, match="expected 60 fitness values"):
        opt.tell(np.zeros(59))
    with pytest.raises(ValueError, match="-inf"):
        opt.tell(np.r_[-np.inf, np.zeros(59)])
    opt.tell(np.r_[np.nan, np.ones(59)])  # NaN counts as infeasible
    assert opt.best_f == 1.0


def test_ask_after_stop_raises():
    lower, upper, _, fitness, initial = problem(6)
    s = replace(GASettings.default(), max_generations=2)
    opt = GeneticAlgorithm(lower, upper, s, 0, initial)
    run(opt, fitness)
    with pytest.raises(RuntimeError, match="stopped"):
        opt.ask()

"""Fig. 8 fitness: checks before and after the simulation, graded values, cache, workers."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

import gridshell.optimize.evaluation as evaluation
from gridshell.design.design import paper_design
from gridshell.mechanics.presets import PRESETS
from gridshell.optimize.evaluation import STAGE_PENALTY, FitnessEvaluator, FitnessSettings
from gridshell.simulation import LOOP_DISTANCE_REL, SimulationSettings, simulate

FAST = SimulationSettings(nodes_per_cell=2)
TABLE2 = paper_design("hemisphere")
#: Genes violating GC3 (radius above the bound), geometrically unreachable ends, non-finite.
OUT_OF_BOUNDS = np.array([5.0, 0.74, 0.31, 0.70, 0.51, 0.66])
UNREACHABLE = np.array([0.35, 0.33, 0.31, 0.70, 0.51, 0.66])
NOT_A_NUMBER = np.array([0.78, np.nan, 0.31, 0.70, 0.51, 0.66])


@pytest.fixture
def counted(monkeypatch):
    """Count forward simulations run by the evaluator in this process."""
    calls = []

    def counting(design, settings=None, warm_start=None):
        calls.append(design.genes.copy())
        return simulate(design, settings, warm_start)

    monkeypatch.setattr(evaluation, "simulate", counting)
    return calls


def evaluator(**settings) -> FitnessEvaluator:
    return FitnessEvaluator(TABLE2.target, 5, FitnessSettings(simulation=FAST, **settings))


def test_infeasible_genes_are_rejected_with_their_reason_without_a_simulation(counted):
    ev = evaluator()
    fitness, reasons, ran = ev.evaluate(np.array([OUT_OF_BOUNDS, UNREACHABLE, NOT_A_NUMBER]))
    assert np.all(fitness == np.inf)
    assert reasons[0].startswith("GC3a: R_x1 = 5 m outside [0.1, 3]")
    assert reasons[0].endswith("more)")  # GC3b on R_y1 too
    assert reasons[1].startswith("reachability: NOT reachable: worst ratio")
    assert reasons[2].startswith("invalid design: genes must be finite")
    assert ran == 0 and ev.n_simulations == 0 and counted == []


def test_a_simulation_that_raises_is_recorded_not_raised(monkeypatch):
    def broken(design, settings=None, warm_start=None):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr(evaluation, "simulate", broken)
    fitness, reasons, ran = evaluator().evaluate(TABLE2.genes)
    assert fitness[0] == np.inf and ran == 1
    assert reasons == ["simulation failed: ZeroDivisionError: division by zero"]


def test_graded_values_rank_infeasible_designs_by_stage_behind_feasible_ones():
    ev = evaluator()
    x = np.array([TABLE2.genes, OUT_OF_BOUNDS, UNREACHABLE, NOT_A_NUMBER])
    fitness, _, _ = ev.evaluate(x)
    graded = ev.graded_fitness(x)
    assert graded[0] == fitness[0] < 1.0
    for value, stage in zip(graded[1:], ("constraints", "reachability", "invalid"), strict=True):
        assert STAGE_PENALTY[stage] <= value < STAGE_PENALTY[stage] + 1
    assert np.all(np.isfinite(graded))


def test_a_rod_angle_at_zero_is_named_and_graded_finitely():
    at_zero = TABLE2.genes.copy()
    at_zero[3] = 0.0  # theta_x3: GC2 puts rod x3 at an infinite radius, its offset at inf m
    fitness, reasons, ran = evaluator().evaluate(at_zero)
    assert fitness[0] == np.inf and ran == 0
    assert reasons[0].startswith("GC2a: rod x3 sits at inf m")
    assert evaluator().graded_fitness(at_zero[None])[0] == STAGE_PENALTY["constraints"] + 1.0


def test_a_valid_design_scores_eq22_of_its_simulation(counted):
    fitness, reasons, ran = evaluator().evaluate(TABLE2.genes)
    expected = simulate(TABLE2, FAST).fit.fitness
    assert reasons == ["ok"] and ran == 1 and len(counted) == 1
    assert fitness[0] == expected


def _shape(z_min: float, max_strain: float, station_max: float = 0.01) -> SimpleNamespace:
    """A converged, stable simulation outcome with the given lowest node, strain and largest
    station distance (relative to R_eq)."""
    return SimpleNamespace(
        converged=True,
        stability=SimpleNamespace(stable=True),
        gc7_ok=z_min >= 0,
        z_min=z_min,
        max_strain=max_strain,
        fit=SimpleNamespace(
            equivalent_radius=0.5,
            fitness=0.01,
            station_max_distance_rel=station_max,
            loop=station_max > LOOP_DISTANCE_REL,
        ),
    )


def test_a_rod_loop_fails_the_shape_checks_graded_by_its_excess():
    settings = FitnessSettings()
    loop = evaluation.check_result(_shape(0.0, 0.005, 0.075), settings)
    assert loop.fitness == np.inf
    assert loop.reason == "rod loop: a station 7.5 % of R_eq from the target (bound 5 %)"
    w = settings.shape_penalty_weight
    assert loop.graded == pytest.approx(0.01 + w * 0.5)  # 7.5 / 5 - 1
    both = evaluation.check_result(_shape(0.0, 0.02, 0.075), settings)
    assert both.graded == pytest.approx(0.01 + w * 1.5) and "strain 0.02" in both.reason
    admitted = evaluation.check_result(
        _shape(0.0, 0.005, 0.075), replace(settings, reject_loops=False)
    )
    assert admitted.reason == evaluation.OK and admitted.fitness == 0.01


def test_a_shape_whose_fitness_has_no_value_is_rejected_with_the_reason():
    undefined = _shape(0.0, 0.005)
    undefined.fit.fitness = np.nan  # a node where the target's formula has no value
    verdict = evaluation.check_result(undefined, FitnessSettings())
    assert verdict.fitness == np.inf and np.isfinite(verdict.graded)
    assert verdict.reason == "eq. (22) is nan: the target's residual has no value at some node"


def test_ground_and_strain_violations_share_one_graded_measure():
    settings = FitnessSettings()  # strain limit 1 %
    w = settings.shape_penalty_weight
    below = evaluation.check_result(_shape(-0.005, 0.005), settings)
    assert below.reason.startswith("GC7") and "strain" not in below.reason
    assert below.fitness == np.inf
    assert below.graded == pytest.approx(0.01 + w * 1.0)  # 5 mm = 1 % of R_eq: m = 1
    both = evaluation.check_result(_shape(-0.005, 0.02), settings)
    assert "GC7" in both.reason and "strain 0.02" in both.reason
    assert both.graded == pytest.approx(0.01 + w * 2.0)  # m = 1 + (2 - 1)
    deeper = evaluation.check_result(_shape(-0.05, 0.005), settings)
    assert below.graded < both.graded < deeper.graded < STAGE_PENALTY["stability"]
    assert evaluation.check_result(_shape(0.0, 0.005), settings).reason == evaluation.OK


def test_a_shape_just_over_the_limit_ranks_next_to_its_feasible_neighbours():
    """Exact penalty: eq. (22) plus the weighted excess, so a design straining 1.001 % ranks between
    feasible designs (not behind all of them); a far worse shape is capped below the other
    stages' bands, and the penalty grows with the excess throughout."""
    settings = FitnessSettings()
    just_over = evaluation.check_result(_shape(0.0, 0.01001), settings)
    assert just_over.fitness == np.inf and just_over.reason.startswith("strain 0.01001")
    assert just_over.graded == pytest.approx(0.01 + settings.shape_penalty_weight * 0.001)
    assert 0.01 < just_over.graded < 0.02
    strains = np.linspace(0.0101, 2.0, 200)
    graded = [evaluation.check_result(_shape(0.0, e), settings).graded for e in strains]
    assert np.all(np.diff(graded) > 0)
    assert graded[-1] < STAGE_PENALTY["shape"] + 1 < STAGE_PENALTY["stability"]


def test_the_shape_penalty_weight_scales_the_excess_and_must_be_positive():
    heavy = FitnessSettings(shape_penalty_weight=10.0)
    assert evaluation.check_result(_shape(0.0, 0.0101), heavy).graded == pytest.approx(0.01 + 0.1)
    for bad in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="shape_penalty_weight must be finite and > 0"):
            FitnessSettings(shape_penalty_weight=bad)


def test_a_shape_without_a_finite_fitness_keeps_the_band_value():
    outcome = _shape(-0.005, 0.005)
    outcome.fit.fitness = np.nan
    rejected = evaluation.check_result(outcome, FitnessSettings())
    assert rejected.graded == pytest.approx(10.0 + 1.0 / 2.0)


def test_a_strain_above_the_limit_is_rejected_after_the_simulation():
    ev = evaluator(strain_limit=1e-6)
    fitness, reasons, ran = ev.evaluate(TABLE2.genes)
    assert fitness[0] == np.inf and ran == 1
    assert reasons[0].startswith("strain ") and "above the limit 1e-06" in reasons[0]
    graded = ev.graded_fitness(TABLE2.genes)[0]
    assert np.isfinite(graded) and graded < STAGE_PENALTY["shape"] + 1


def test_identical_genes_are_simulated_once(counted):
    ev = evaluator()
    x = np.array([TABLE2.genes, TABLE2.genes, TABLE2.genes + 0.01])
    first, _, ran_first = ev.evaluate(x)
    again, _, ran_again = ev.evaluate(x[::-1])
    assert ran_first == 2 and len(counted) == 2
    assert ran_again == 0 and len(counted) == 2 and ev.n_simulations == 2
    np.testing.assert_array_equal(again, first[::-1])


def test_cache_round_trips_through_plain_tuples():
    ev = evaluator()
    ev.evaluate(np.array([TABLE2.genes, OUT_OF_BOUNDS]))
    fresh = evaluator()
    fresh.load_cache(ev.export_cache())
    assert fresh.evaluate(np.array([OUT_OF_BOUNDS, TABLE2.genes]))[2] == 0
    assert fresh.cache == ev.cache


def test_two_workers_give_the_same_values_as_one():
    rng = np.random.default_rng(3)
    x = TABLE2.genes + rng.normal(0.0, 0.03, (5, 6))
    x = np.vstack([x, OUT_OF_BOUNDS, x[0]])
    settings = FitnessSettings(simulation=FAST, reject_loops=False)  # some rows loop
    one = FitnessEvaluator(TABLE2.target, 5, settings).evaluate(x)
    with FitnessEvaluator(TABLE2.target, 5, settings, workers=2) as ev:
        two = ev.evaluate(x)
    np.testing.assert_array_equal(two[0], one[0])
    assert two[1:] == one[1:]
    assert np.isfinite(one[0]).sum() >= 2  # the comparison covers simulated designs


@pytest.mark.parametrize(
    "kwargs, named",
    [
        ({"strain_limit": 0.0}, "strain_limit"),
        ({"final_angle_reading": "spiral"}, "spiral"),
    ],
)
def test_bad_fitness_settings_are_refused(kwargs, named):
    with pytest.raises(ValueError, match=named):
        FitnessSettings(**kwargs)


def test_bad_worker_count_and_gene_shape_are_refused():
    with pytest.raises(ValueError, match="workers"):
        FitnessEvaluator(TABLE2.target, 5, workers=0)
    with pytest.raises(ValueError, match=r"\(k, 6\)"):
        evaluator().evaluate(np.zeros((2, 5)))


def test_the_station_measure_scores_the_station_fitness(counted):
    fitness, reasons, _ = evaluator(measure="station").evaluate(TABLE2.genes)
    fit = simulate(TABLE2, FAST).fit
    assert reasons == ["ok"] and fitness[0] == fit.station_fitness != fit.fitness
    with pytest.raises(ValueError, match="unknown fitness measure 'mean'"):
        FitnessSettings(measure="mean")


def test_utilisation_above_its_limit_is_a_shape_violation():
    """The paper's rod bends to fibre strains of about 3.5 % in the Table 2 hemisphere at 2
    edges per cell: utilisation about 3.5 against f = 0.01 E; off by default."""
    rated = SimulationSettings(nodes_per_cell=2, section=PRESETS["paper-rod"].section)
    u = simulate(TABLE2, rated).stresses.max_utilisation
    assert 2 < u < 5
    fitness, reasons, _ = FitnessEvaluator(
        TABLE2.target, 5, FitnessSettings(simulation=rated)
    ).evaluate(TABLE2.genes)
    assert reasons == ["ok"]
    strict = FitnessEvaluator(
        TABLE2.target, 5, FitnessSettings(simulation=rated, utilisation_limit=1.0)
    )
    fitness, reasons, _ = strict.evaluate(TABLE2.genes)
    assert fitness[0] == np.inf and reasons[0].startswith(f"utilisation {u:.4g} above the limit 1")
    assert "bending" in reasons[0]
    graded, w = strict.graded_fitness(TABLE2.genes)[0], FitnessSettings.shape_penalty_weight
    assert graded == pytest.approx(
        min(simulate(TABLE2, rated).fit.fitness + w * (u - 1), 10 + (u - 1) / u)
    )
    loose = FitnessEvaluator(
        TABLE2.target, 5, FitnessSettings(simulation=rated, utilisation_limit=5.0)
    )
    assert loose.evaluate(TABLE2.genes)[1] == ["ok"]


def test_a_utilisation_limit_needs_a_rod_with_strengths():
    with pytest.raises(ValueError, match="utilisation_limit needs a rod with design strengths"):
        FitnessSettings(utilisation_limit=1.0)
    with pytest.raises(ValueError, match="utilisation_limit must be finite and > 0"):
        FitnessSettings(
            utilisation_limit=0.0,
            simulation=SimulationSettings(section=PRESETS["paper-rod"].section),
        )

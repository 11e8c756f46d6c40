"""The accuracy study: the quick variant runs end to end through the CLI and writes its files;
Pareto fronts, the choice of a default and the power-law fit are checked on their own."""

import numpy as np
import pytest

from gridshell.cli import main
from gridshell.io import read_dataset
from gridshell.studies.accuracy import (
    DEFAULT_SETTING,
    FAILED,
    OK,
    STATUSES,
    AccuracyStudy,
    Setting,
    annotate,
    choose_default,
    chosen_table,
    fit_power_law,
    pareto_front,
    pareto_table,
    planned_settings,
)

FILES = (
    "accuracy.nc",
    "accuracy.png",
    "accuracy.pdf",
    "accuracy_cost.png",
    "accuracy_cost.pdf",
    "accuracy_pareto.csv",
    "accuracy_pareto.md",
    "accuracy_chosen.csv",
    "accuracy_chosen.md",
)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("accuracy")
    assert main(["study", "accuracy", "--quick", "--targets", "hemisphere", "--out", str(out)]) == 0
    return out


@pytest.fixture
def ds(quick):
    return read_dataset(quick / "accuracy.nc")


def test_cli_writes_dataset_figures_and_tables(quick, ds):
    for name in FILES:
        assert (quick / name).stat().st_size > 0, name
    for name in list(ds.data_vars) + list(ds.coords):
        assert {"units", "long_name"} <= set(ds[name].attrs), name
    assert {
        "max_distance_m",
        "fitness_rtol",
        "threshold_reason",
        "study",
        "reference_setting",
    } <= set(ds.attrs)
    assert list(ds.target.values) == ["hemisphere"]
    assert ds.status.attrs["flag_meanings"].split() == list(STATUSES)
    default = int(ds.default_run)
    assert ds.label.values[default] == DEFAULT_SETTING.label
    ok = ds.status.values[0] == OK
    assert np.all(np.isfinite(ds.max_distance.values[0][ok]))
    assert np.all(ds.wall_time.values > 0)
    # the fine reference is close to its own check solve, the coarse K = 1 run is not
    assert float(ds.reference_check_distance[0]) < 1e-3
    k1 = int(np.flatnonzero((ds.nodes_per_cell.values == 1) & (ds.knob.values != "grid"))[0])
    assert float(ds.max_distance[0, k1]) > 5e-3
    assert int(ds.rankable[0]) == 1
    # at the search's K = 4 the node mean carries its sampling bias, the station mean does not
    k4 = int(np.flatnonzero((ds.nodes_per_cell.values == 4) & (ds.knob.values == "default"))[0])
    assert float(ds.station_fitness_rel_error[0, k4]) < 0.01
    assert float(ds.station_fitness_rel_error[0, k4]) < float(ds.fitness_rel_error[0, k4]) / 2
    assert float(ds.reference_check_station_fitness_rel[0]) < 0.01
    assert ds.sizes["rods"] == 2 and np.all(np.diff(ds.scaling_free_dofs.values) > 0)


def test_failed_run_is_recorded_not_dropped(ds):
    explicit = np.flatnonzero(ds.joint.values == "spring-explicit")
    assert len(explicit) == 1
    run = int(explicit[0])
    assert int(ds.status[0, run]) == FAILED
    assert "blow-up" in str(ds.reason.values[0, run])
    assert np.isfinite(float(ds.wall_time[0, run])) and float(ds.wall_time[0, run]) > 0
    assert np.isnan(float(ds.max_distance[0, run]))  # no answer, no fake error
    assert not int(ds.on_front[0, run]) and not int(ds.on_front_fitness[0, run])


def test_the_choice_reads_the_fitness_error_of_the_measure_asked_for(ds):
    """Only the station error of the default run is pushed over the threshold: the node choice
    keeps it where it qualifies, the station choice never picks it."""
    default = int(ds.default_run)
    ds["max_distance"][0, :] = 0.0
    ds["fitness_rel_error"][0, :] = 0.0
    ds["station_fitness_rel_error"][0, :] = 0.0
    ds["station_fitness_rel_error"][0, default] = 1.0
    ok = ds.status.values[0] == OK
    cheapest = int(np.flatnonzero(ok)[np.argmin(ds.wall_time.values[0, ok])])
    ds["wall_time"][0, default] = 0.5 * float(ds.wall_time[0, cheapest])  # the cheapest now
    assert choose_default(ds, 1.0, 0.1) == default
    assert choose_default(ds, 1.0, 0.1, measure="station") not in (None, default)
    with pytest.raises(ValueError, match="unknown fitness measure 'mean'"):
        choose_default(ds, measure="mean")


def test_front_and_choice_never_contain_failed_or_nan(ds):
    # make the cheapest ok run fail: it must leave the front and the choice, without NaN
    ok = np.flatnonzero(ds.status.values[0] == OK)
    cheapest = int(ok[np.argmin(ds.wall_time.values[0, ok])])
    assert int(ds.on_front[0, cheapest])
    ds["status"][0, cheapest] = FAILED
    ds["max_distance"][0, cheapest] = np.nan
    ds["fitness_rel_error"][0, cheapest] = np.nan
    ds.attrs["max_distance_m"], ds.attrs["fitness_rtol"] = 1.0, 10.0  # everything else ok
    ds = annotate(ds)
    assert not int(ds.on_front[0, cheapest])
    chosen = int(ds.chosen_run)
    assert chosen >= 0 and chosen != cheapest and int(ds.status[0, chosen]) == OK
    table = pareto_table(ds)
    assert "failed" not in set(table.status)
    assert not table[["wall [ms]", "max dist [mm]", "fitness err [%]"]].isna().any().any()
    picks = chosen_table(ds)
    assert not picks[["wall [ms]", "max dist [mm]"]].isna().any().any()


def _dominates(cost, error, j, i):
    return (
        cost[j] <= cost[i] and error[j] <= error[i] and (cost[j] < cost[i] or error[j] < error[i])
    )


def test_pareto_front_is_non_dominated_and_complete():
    rng = np.random.default_rng(1)
    cost, error = rng.lognormal(size=60), rng.lognormal(size=60)
    cost[5], error[7] = 1e-3, 1e-3  # a cheapest and a most accurate point
    valid = np.ones(60, dtype=bool)
    valid[11] = False
    cost[11], error[11] = 1e-9, 1e-9  # invalid: dominates nothing
    error[13] = np.nan
    front = pareto_front(cost, error, valid)
    assert front[5] and front[7] and not front[11] and not front[13]
    use = [i for i in range(60) if valid[i] and np.isfinite(error[i])]
    for i in use:
        dominated = any(_dominates(cost, error, j, i) for j in use if j != i)
        assert front[i] == (not dominated), i
    assert 2 < front.sum() < 30


def test_pareto_front_of_the_study(ds):
    cost, error = ds.wall_time.values[0], ds.max_distance.values[0]
    ok = ds.status.values[0] == OK
    front = ds.on_front.values[0].astype(bool)
    assert front[np.flatnonzero(ok)[np.argmin(cost[ok])]]
    # the most accurate point, or one as accurate within the front's resolution, is on it
    resolution = float(ds.attrs["front_resolution"])
    assert error[front].min() <= (1 + resolution) * error[ok].min()
    for i in np.flatnonzero(front):
        assert not any(_dominates(cost, error, j, i) for j in np.flatnonzero(ok) if j != i)


def test_choose_default_respects_threshold_and_picks_cheapest(ds):
    dist, fit, wall = (ds[v].values[0] for v in ("max_distance", "fitness_rel_error", "wall_time"))
    ok = ds.status.values[0] == OK
    for d_max, f_max in ((1e-3, 0.05), (4e-3, 0.4), (0.1, 1.0)):
        chosen = choose_default(ds, d_max, f_max)
        good = ok & (dist <= d_max) & (fit <= f_max)
        assert chosen is not None and good[chosen]
        assert wall[chosen] == wall[good].min()
    assert choose_default(ds, 1e-9, 1e-9) is None
    # a point made cheapest is chosen only while it is within the thresholds
    run = int(np.flatnonzero(ok & (dist <= 4e-3))[-1])
    ds["wall_time"][0, run] = wall.min() / 10
    assert choose_default(ds, 4e-3, 1.0) == run
    assert choose_default(ds, 0.5 * dist[run], 1.0) != run


def test_fit_power_law_recovers_exponent():
    rng = np.random.default_rng(0)
    x = np.geomspace(500, 4000, 6)
    y = 2e-6 * x**1.7 * np.exp(rng.normal(0, 0.01, x.size))
    p, c = fit_power_law(x, y)
    assert p == pytest.approx(1.7, abs=0.03) and c == pytest.approx(2e-6, rel=0.3)
    y[2] = np.nan  # a failed point is ignored
    assert fit_power_law(x, y)[0] == pytest.approx(1.7, abs=0.03)
    assert np.isnan(fit_power_law([1000.0], [0.1])[0])


def test_plan_and_settings():
    plan = planned_settings(AccuracyStudy())
    settings = [s for s, _ in plan]
    assert plan[0] == (DEFAULT_SETTING, "default") and len(set(settings)) == len(settings)
    assert all(s.solver == "dynamic" for s in settings if s.joint == "spring-explicit")
    sim = Setting(first_step=0.05, growth=2.0, dt=0.05).simulation_settings()
    assert (sim.static.first_step, sim.static.growth, sim.dynamic.dt) == (0.05, 2.0, 0.05)
    with pytest.raises(ValueError, match="torus"):
        AccuracyStudy(targets=("torus",))
    with pytest.raises(ValueError, match="odd"):
        AccuracyStudy(rods_per_direction=(6,))


def test_pareto_front_resolution_drops_negligible_gains():
    rng = np.random.default_rng(2)
    cost, error = rng.lognormal(size=80), rng.lognormal(size=80)
    cost[3], error[3] = 2.0, 1e-3  # most accurate ...
    cost[4], error[4] = 1.5, 1.005e-3  # ... but a cheaper one is within 1 %
    exact, coarse = pareto_front(cost, error), pareto_front(cost, error, resolution=0.01)
    assert exact[3] and exact[4] and not coarse[3] and coarse[4]
    assert np.all(exact[coarse]) and coarse[np.argmin(cost)]
    assert error[coarse].min() <= 1.01 * error.min()

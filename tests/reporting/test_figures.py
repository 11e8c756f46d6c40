"""Figures and tables are written from a tiny real simulation and a synthetic history."""

import numpy as np
import pytest

from gridshell.design.design import Design
from gridshell.design.initial_guess import initial_genes
from gridshell.io import simulation_dataset
from gridshell.optimize.history import GenerationRecord, History, final_variables
from gridshell.reporting import figures, tables
from gridshell.simulation import SimulationSettings, simulate
from gridshell.surfaces import paper_target


def _simulated(name: str, n: int = 5):
    target = paper_target(name)
    design = Design(target, n, initial_genes(target, n))
    settings = SimulationSettings(nodes_per_cell=2, snapshots=(0.0, 0.5, 1.0))
    return simulation_dataset(simulate(design, settings), design, settings)


@pytest.fixture(scope="module")
def hemisphere():
    return _simulated("hemisphere")


@pytest.fixture(scope="module")
def history(hemisphere):
    rng = np.random.default_rng(0)
    genes = hemisphere.genes.values
    records = [
        GenerationRecord(
            genes + 0.01 * rng.standard_normal((4, genes.size)),
            np.array([0.3, np.inf, 0.2 - 0.05 * g, 0.4]),
            ("ok", "GC4", "ok", "ok"),
            4 * (g + 1),
            1.5 * (g + 1),
        )
        for g in range(3)
    ]
    h = History(
        list(hemisphere.gene.values),
        "hemisphere",
        "{}",
        {
            "target_name": "hemisphere",
            "rods": np.int64(10),
            "optimizer": "cmaes",
            "seed": np.int64(0),
        },
        records,
    )
    final = final_variables(h.gene_names, "hemisphere", genes, 0.09, "ok", genes, 0.1, 20)
    return h.dataset(b"state", final)


def test_per_design_figures_are_written(tmp_path, hemisphere, history):
    outs = [
        figures.fitness_history(history, [tmp_path / "f.png", tmp_path / "f.pdf"], hemisphere),
        figures.footprint(hemisphere, tmp_path / "footprint.png"),
        figures.shell(hemisphere, tmp_path / "shell.pdf"),
        figures.profiles(hemisphere, tmp_path / "profiles.png"),
        figures.snapshots(hemisphere, tmp_path / "snapshots.png"),
    ]
    for paths in outs:
        assert all(p.stat().st_size > 1000 for p in paths)


def test_profiles_find_the_central_rods(hemisphere):
    for axis in (0, 1):
        nodes = figures.central_rod(hemisphere, axis)
        assert nodes is not None
        assert np.abs(hemisphere.rest_positions.values[nodes, 1 - axis]).max() < 1e-9


def test_asymmetric_target_gets_both_planes(tmp_path):
    ds = _simulated("semi-ellipsoid")
    assert figures.dataset_target(ds).symmetric is False
    assert figures.profiles(ds, tmp_path / "p.png")[0].exists()


def test_study_figures_and_tables(tmp_path, hemisphere, history):
    figures.rod_study([hemisphere, hemisphere], tmp_path / "rods.png", {10: 0.068})
    figures.optimizer_comparison([history, history], tmp_path / "opt.pdf")
    assert (tmp_path / "rods.png").exists() and (tmp_path / "opt.pdf").exists()
    labelled = history.assign_attrs(label="GA (paper)")
    figures.optimizer_comparison([labelled], tmp_path / "opt_time.png", wall_time=True)
    assert (tmp_path / "opt_time.png").exists()
    t2 = tables.table2([hemisphere])
    assert list(t2.index) == list(hemisphere.gene.values)
    summary = tables.summary([history], [hemisphere], [hemisphere])
    row = summary.iloc[0]
    assert row["paper fitness"] == 0.068 and row["simulations"] == 20
    assert row["final fitness (search)"] == pytest.approx(0.09)
    tables.write_table(summary, tmp_path / "s.csv", tmp_path / "s.md")
    assert "hemisphere" in (tmp_path / "s.md").read_text()


def test_summary_sets_the_goal_from_the_paper_and_its_own_design(hemisphere, history):
    ours = hemisphere.assign_attrs(fitness_check="ok").assign(rod_loop=0)  # valid
    fitness, search = float(ours.fitness), float(history.final_fitness)  # 0.09 at search

    def own(factor, check="ok"):
        """The paper's design scoring ``factor`` times ours at both fidelities."""
        return ours.assign(fitness=factor * fitness).assign_attrs(
            fitness_check=check, search_fitness=factor * search, search_fitness_check=check
        )

    row = tables.summary([history], [ours], [ours], [own(0.5)]).iloc[0]
    assert row["goal (reference)"] == pytest.approx(min(0.068, fitness / 2))
    assert row["goal (search)"] == pytest.approx(min(0.068, search / 2))
    assert row["meets goal (reference)"] == row["meets goal (search)"] == "no"
    row = tables.summary([history], [ours], [ours], [own(2.0)]).iloc[0]
    assert fitness < 0.068 and row["meets goal (reference)"] == "yes"
    assert row["goal (search)"] == 0.068 and row["meets goal (search)"] == "no"  # 0.09 > 0.068
    invalid = own(0.5, "strain 0.37 above the limit 0.01")
    row = tables.summary([history], [ours], [ours], [invalid]).iloc[0]
    assert row["goal (reference)"] == 0.068
    assert row["Table 2 design valid (reference)"].startswith("strain")
    unstable = ours.assign_attrs(fitness_check="unstable equilibrium")
    row = tables.summary([history], [unstable], [ours], [invalid]).iloc[0]
    assert row["valid"] == "no" and row["why not"] == "unstable equilibrium"
    assert row["meets goal (reference)"] == "no"


def test_a_rod_loop_makes_a_run_invalid_and_says_how_far(hemisphere, history):
    """The reference checks name a rod loop (gridshell.optimize.evaluation); the row says so
    and gives the largest station distance."""
    why = "rod loop: a station 7.31 % of R_eq from the target (bound 5 %)"
    looping = hemisphere.assign_attrs(fitness_check=why).assign(
        rod_loop=1, station_max_distance_rel=0.0731
    )
    row = tables.summary([history], [looping], [hemisphere]).iloc[0]
    assert row["valid"] == "no" and row["meets goal (reference)"] == "no"
    assert row["why not"] == why
    assert row["max distance / R_eq [%]"] == pytest.approx(7.31)


def test_rod_counts_without_a_table2_design_take_the_paper_value_as_goal():
    assert tables.paper_number("about 0.12") == 0.12 and tables.paper_number(0.15) == 0.15
    assert np.isnan(tables.paper_number(""))


def test_the_design_summary_spreads_the_seeds(hemisphere, history):
    """Three seeds of one design: best / median / worst fitness, counts of valid runs and of
    runs meeting the goal, each reason once with its seeds, medians of the cost."""
    runs = []
    for seed, (fitness, check) in enumerate(((0.004, "ok"), (0.02, "ok"), (0.009, "GC7: x"))):
        ref = hemisphere.assign(fitness=fitness, rod_loop=0).assign_attrs(fitness_check=check)
        run = history.assign_attrs(seed=seed).assign(total_simulations=100 * (seed + 1))
        runs.append((run, ref))
    table = tables.summary([h for h, _ in runs], [r for _, r in runs], [hemisphere])
    row = tables.design_summary(table).iloc[0]
    assert row["seeds"] == 3 and row["fitness"] == "0.004 / 0.009 / 0.02"
    assert row["valid"] == "2 of 3" and row["why not"] == "GC7: x (seed 2)"
    assert row["goal"] == 0.068 and row["meets goal"] == "2 of 3"
    assert row["simulations"] == 200
    assert row["max distance / R_eq [%]"] == pytest.approx(
        100 * float(hemisphere.station_max_distance_rel)
    )
    single = tables.design_summary(table.iloc[:1]).iloc[0]
    assert single["fitness"] == "0.004" and single["valid"] == "yes"

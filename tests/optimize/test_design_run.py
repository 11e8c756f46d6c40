"""Design runs: history file, same result for 1 and 2 workers, kill-and-resume, refinement, CLI."""

import json
import logging

import numpy as np
import pytest

import gridshell.optimize.refine as refine_module
from gridshell import cli
from gridshell.design.constraints import ConstraintSettings
from gridshell.design.design import Design, paper_design
from gridshell.io import read_dataset
from gridshell.optimize.cmaes import CMAESSettings
from gridshell.optimize.evaluation import FitnessEvaluator, FitnessSettings
from gridshell.optimize.ga import GASettings
from gridshell.optimize.history import best_path, read_history
from gridshell.optimize.refine import RefineSettings, refine, shape_residual
from gridshell.optimize.run import run_design
from gridshell.optimize.run_settings import gene_bounds, rod_scaled_sigma0
from gridshell.simulation import SimulationSettings, simulate

FITNESS = FitnessSettings(simulation=SimulationSettings(nodes_per_cell=2))
TABLE2 = paper_design("hemisphere")
TARGET = TABLE2.target
GA = GASettings(population_size=8, max_generations=2)
CMA = CMAESSettings(population_size=6, sigma0=0.05, max_evaluations=12)
COMPARED = (
    "genes",
    "fitness",
    "reason",
    "population_size",
    "best_fitness_so_far",
    "best_genes_so_far",
    "n_simulations",
)


class Killed(Exception):
    """Raised from the progress callback to interrupt a run."""


def kill_after(generation: int):
    def progress(report):
        if report.generation == generation:
            raise Killed

    return progress


def run(path, optimizer="ga", **kwargs):
    settings = {"ga_settings": GA} if optimizer == "ga" else {"cmaes_settings": CMA}
    return run_design(
        TARGET, 5, optimizer, seed=1, out=path, fitness_settings=FITNESS, **settings, **kwargs
    )


@pytest.fixture(scope="module")
def ga_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("ga") / "design.nc"
    return run(path), read_dataset(path)


def assert_same_history(a, b):
    for name in COMPARED:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


def test_history_holds_every_generation_and_the_final_design(ga_run):
    outcome, ds = ga_run
    assert ds.sizes["generation"] == 3 and ds.sizes["individual"] == 8
    assert ds.attrs["status"] == "finished" and ds.attrs["optimizer"] == "ga"
    assert ds.attrs["target_name"] == "hemisphere" and int(ds.attrs["rods"]) == 10
    for name in ds.data_vars:
        values = ds[name].values
        if values.dtype.kind == "f":
            assert not np.isnan(values).any(), name
            if name not in (
                "fitness",
                "best_fitness_so_far",
                "final_fitness",
                "optimizer_best_fitness",
            ):
                assert np.isfinite(values).all(), name
    feasible = ds.reason.values == "ok"
    assert np.isfinite(ds.fitness.values[feasible]).all()
    assert np.isinf(ds.fitness.values[~feasible]).all()
    best = ds.best_fitness_so_far.values
    assert np.all(np.diff(best) <= 0) and best[-1] == np.min(ds.fitness.values)
    assert float(ds.final_fitness) == outcome.fitness == outcome.optimizer_fitness
    assert int(ds.n_simulations[-1]) == outcome.optimizer_simulations
    assert outcome.n_simulations == outcome.optimizer_simulations + 1  # final re-simulation
    shape = read_dataset(best_path(outcome.history_path))
    assert float(shape.fitness) == outcome.fitness
    np.testing.assert_array_equal(shape.genes.values, outcome.genes)


def test_the_elites_are_not_simulated_again(ga_run):
    _, ds = ga_run
    distinct = {row.tobytes() for row in ds.genes.values.reshape(-1, 6)}
    simulated_at_most = len(distinct)
    assert int(ds.n_simulations[-1]) <= simulated_at_most < 3 * 8


def test_two_workers_give_the_same_history(ga_run, tmp_path, caplog):
    _, one = ga_run
    with caplog.at_level(logging.INFO, logger="gridshell"):
        run(tmp_path / "two.nc", workers=2)
    assert_same_history(read_dataset(tmp_path / "two.nc"), one)
    assert "starting 2 simulation worker processes (spawn) for hemisphere, 10 rods" in [
        r.getMessage() for r in caplog.records
    ]


def test_kill_and_resume_gives_the_uninterrupted_result(ga_run, tmp_path, caplog):
    outcome, full = ga_run
    path = tmp_path / "killed.nc"
    with pytest.raises(Killed):
        run(path, progress=kill_after(1))
    partial = read_dataset(path)
    assert partial.sizes["generation"] == 2 and partial.attrs["status"] == "running"
    with caplog.at_level(logging.INFO, logger="gridshell.optimize.run"):
        resumed = run(path)
    start, resume, stop = (r.getMessage() for r in caplog.records)
    assert start.startswith("design run: target hemisphere, 10 rods, optimizer ga, seed 1")
    assert "budget at most 2 generations of 8" in start
    assert resume == f"resuming from {path} after generation 1 (2 generations read)"
    assert stop.startswith("ga stopped after 3 generations") and "max_generations" in stop
    assert resumed.resumed_generations == 2
    np.testing.assert_array_equal(resumed.genes, outcome.genes)
    assert resumed.fitness == outcome.fitness
    assert resumed.n_simulations == outcome.n_simulations
    assert_same_history(read_dataset(path), full)


def test_cmaes_kill_and_resume_gives_the_uninterrupted_result(tmp_path):
    whole = run(tmp_path / "whole.nc", "cmaes")
    with pytest.raises(Killed):
        run(tmp_path / "killed.nc", "cmaes", progress=kill_after(0))
    resumed = run(tmp_path / "killed.nc", "cmaes")
    assert resumed.resumed_generations == 1 and resumed.generations == whole.generations
    np.testing.assert_array_equal(resumed.genes, whole.genes)
    assert_same_history(read_dataset(tmp_path / "killed.nc"), read_dataset(tmp_path / "whole.nc"))


def test_resume_refuses_other_settings_unless_overwriting(tmp_path):
    path = tmp_path / "design.nc"
    with pytest.raises(Killed):
        run(path, progress=kill_after(0))
    other = FitnessSettings(simulation=FITNESS.simulation, strain_limit=0.02)
    with pytest.raises(ValueError, match=r"fitness\.strain_limit: stored 0\.01, now 0\.02"):
        run_design(TARGET, 5, "ga", seed=1, out=path, ga_settings=GA, fitness_settings=other)
    with pytest.raises(Killed):
        run_design(
            TARGET,
            5,
            "ga",
            seed=1,
            out=path,
            ga_settings=GA,
            fitness_settings=other,
            overwrite=True,
            progress=kill_after(0),
        )
    assert '"strain_limit": 0.02' in read_dataset(path).attrs["settings"]


def test_gene_bounds_follow_the_gene_name_prefix():
    lower, upper = gene_bounds(
        ["R_x1", "theta_x2", "theta_Fx2"], ConstraintSettings(radius_bounds=(0.2, 2.0))
    )
    np.testing.assert_array_equal(lower, [0.2, 0.0, 0.0])
    np.testing.assert_array_equal(upper, [2.0, np.pi / 2, np.pi / 2])


def test_cmaes_step_shrinks_with_the_gap_between_rods(tmp_path):
    assert rod_scaled_sigma0(0.08, 5) == pytest.approx(0.08)  # 10 rods: as given
    assert rod_scaled_sigma0(0.08, 13) == pytest.approx(0.08 / 3)  # 26 rods: 6 gaps, not 2
    out = run_design(
        paper_design("gaussian").target, 7, "cmaes", 0, out=tmp_path / "g.nc", cmaes_settings=CMA
    )
    config = json.loads(read_history(out.history_path)[0])
    assert config["optimizer_settings"]["sigma0"] == pytest.approx(0.05 * 2 / 3)


def test_residual_length_does_not_depend_on_the_node_count():
    other = Design(TARGET, 5, TABLE2.genes + np.array([0.05, 0, 0, 0, 0, 0]))
    a, b = simulate(TABLE2, FITNESS.simulation), simulate(other, FITNESS.simulation)
    assert a.network.n_nodes != b.network.n_nodes
    assert shape_residual(a, TARGET, 8).shape == shape_residual(b, TARGET, 8).shape == (80,)


def test_refinement_does_not_worsen_a_valid_design_and_counts_its_simulations(monkeypatch, caplog):
    calls = []

    def counting(design, settings=None, warm_start=None):
        calls.append(warm_start is not None)
        return simulate(design, settings, warm_start)

    monkeypatch.setattr(refine_module, "simulate", counting)
    start = TABLE2.genes + np.array([0.01, -0.005, 0.005, 0.0, 0.005, -0.005])
    ev = FitnessEvaluator(TARGET, 5, FITNESS)
    start_fitness = ev.evaluate(start)[0][0]
    lower, upper = gene_bounds(TABLE2.gene_names, FITNESS.constraints)
    with caplog.at_level(logging.INFO, logger="gridshell.optimize.refine"):
        out = refine(ev, start, lower, upper, RefineSettings(max_evaluations=3))
    verdict = "accepted" if out.accepted else "rejected"
    assert caplog.records[-1].getMessage().startswith(f"refinement {verdict}: start fitness")
    assert out.start_fitness == start_fitness and np.isfinite(start_fitness)
    assert out.fitness <= out.start_fitness
    if out.accepted:
        assert out.fitness == out.candidate_fitness
    assert out.n_simulations == len(calls) + ev.n_simulations - 1
    assert sum(calls) >= 6  # one warm-started Jacobian: a solve per gene


def test_cli_design_runs_end_to_end(tmp_path, capsys):
    out = tmp_path / "design.nc"
    code = cli.main(
        [
            "--verbose",
            "design",
            "--target",
            "hemisphere",
            "--optimizer",
            "ga",
            "--population",
            "8",
            "--max-generations",
            "1",
            "--nodes-per-cell",
            "2",
            "--seed",
            "1",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    captured = capsys.readouterr()
    lines = captured.out.splitlines()
    assert not any(line.startswith("INFO") for line in lines)  # the log goes to stderr
    assert "INFO gridshell.optimize.run: design run: target hemisphere" in captured.err
    assert "ga stopped after 2 generations" in captured.err
    progress = [line for line in lines if line.startswith("generation")]
    assert len(progress) == 2 and "best fitness" in progress[0] and "simulations" in progress[0]
    assert any(line.startswith("best fitness (eq. 22)") for line in lines)
    ds = read_dataset(out)
    assert ds.sizes["generation"] == 2 and ds.attrs["status"] == "finished"
    assert read_dataset(best_path(out)).attrs["design_history"] == "design.nc"


@pytest.mark.parametrize(
    "argv, named",
    [
        (["--target", "torus"], "'torus'"),
        (["--target", "hemisphere", "--rods", "12"], "12"),
        (
            ["--target", "hemisphere", "--optimizer", "cmaes", "--profile", "paper"],
            "--profile paper",
        ),
        (["--target", "hemisphere", "--max-evaluations", "10"], "--max-evaluations"),
        (
            ["--target", "hemisphere", "--optimizer", "cmaes", "--max-generations", "3"],
            "--max-generations",
        ),
        (["--target", "hemisphere", "--seed", "-1"], "-1"),
        (["--target", "hemisphere", "--strain-limit", "0"], "strain_limit"),
    ],
)
def test_cli_design_bad_input_exits_2_with_a_message(argv, named, tmp_path, capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main(["design", *argv, "--out", str(tmp_path / "d.nc")])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert named in err.splitlines()[-1] and "Traceback" not in err


def test_a_search_can_start_from_the_papers_design(tmp_path):
    """start="paper": the first CMA-ES generation samples around the Table 2 design (its mean),
    the history's configuration says so, and a target without a Table 2 design is refused."""
    cma = CMAESSettings(population_size=4, sigma0=1e-6, max_evaluations=4)
    out = run_design(
        TARGET,
        5,
        "cmaes",
        out=tmp_path / "paper.nc",
        cmaes_settings=cma,
        fitness_settings=FITNESS,
        start="paper",
    )
    first = read_dataset(out.history_path).genes.values[0]
    np.testing.assert_allclose(first, np.tile(TABLE2.genes, (4, 1)), atol=1e-4)
    assert json.loads(read_history(out.history_path)[0])["start"] == "paper"
    with pytest.raises(ValueError, match=r"start 'paper'.*14 rods"):
        run_design(TARGET, 7, "cmaes", cmaes_settings=cma, fitness_settings=FITNESS, start="paper")


def test_a_search_can_start_from_a_given_chromosome(tmp_path):
    """start=<genes>: CMA-ES samples around that chromosome, the history records it, and a
    chromosome of the wrong length is refused with the gene names."""
    cma = CMAESSettings(population_size=4, sigma0=1e-6, max_evaluations=4)
    genes = TABLE2.genes + np.array([0.01, -0.005, 0.005, 0.0, 0.005, -0.005])
    out = run_design(
        TARGET,
        5,
        "cmaes",
        out=tmp_path / "given.nc",
        cmaes_settings=cma,
        fitness_settings=FITNESS,
        start=genes,
    )
    first = read_dataset(out.history_path).genes.values[0]
    np.testing.assert_allclose(first, np.tile(genes, (4, 1)), atol=1e-4)
    np.testing.assert_allclose(json.loads(read_history(out.history_path)[0])["start"], genes)
    with pytest.raises(ValueError, match=r"6 finite genes \(R_x1, R_x2, .*got \[0.5, 0.5\]"):
        run_design(
            TARGET, 5, "cmaes", cmaes_settings=cma, fitness_settings=FITNESS, start=[0.5, 0.5]
        )


def test_a_run_holds_blas_to_one_thread(tmp_path):
    """A seed gives the same run from the library as from the pipeline (one thread per job):
    inside run_design BLAS runs on one thread, whatever the caller allows."""
    from threadpoolctl import threadpool_info, threadpool_limits

    seen = []

    def progress(report):
        seen.extend(pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas")
        raise Killed

    with threadpool_limits(limits=2, user_api="blas"), pytest.raises(Killed):
        run(tmp_path / "threads.nc", progress=progress)
    assert seen and set(seen) == {1}

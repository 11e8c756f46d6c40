"""The Snakemake pipeline: lint, dry runs, the smoke study end to end, config errors."""

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
import yaml

from gridshell.build import design_file_names

ROOT = Path(__file__).resolve().parents[2]
SNAKEMAKE = Path(sys.executable).with_name("snakemake")
SMOKE = ROOT / "config" / "smoke.yaml"


def snakemake(*args, cwd=ROOT, timeout=600):
    return subprocess.run(
        [str(SNAKEMAKE), "-s", str(ROOT / "Snakefile"), *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_lint_is_clean():
    run = snakemake("--lint")
    assert run.returncode == 0, run.stdout + run.stderr


def test_dry_run_of_the_default_config():
    run = snakemake("-n", "-c2", "--forceall", "--directory", ROOT)
    assert run.returncode == 0, run.stderr
    for rule in (
        "initial_guess",
        "inverse_design",
        "reference_simulation",
        "design_figures",
        "rod_study_figure",
        "optimizer_figure",
        "tables",
        "solver_study",
        "accuracy_study",
        "build_status",  # build_files follows from this checkpoint
        "viewer",
        "build_index",
    ):
        assert rule in run.stdout


def test_slurm_profile_dry_run():
    run = snakemake("-n", "--profile", ROOT / "profiles" / "slurm", "--directory", ROOT)
    assert run.returncode == 0, run.stdout + run.stderr


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    """The smoke study run once into a temporary folder."""
    folder = tmp_path_factory.mktemp("smoke")
    run = snakemake("-c2", "--configfile", SMOKE, "--directory", folder)
    assert run.returncode == 0, run.stderr[-3000:]
    return folder


def test_smoke_study_writes_every_figure_and_table(smoke):
    results = smoke / "results"
    for stem in ("hemisphere_10_cmaes_s0", "hemisphere_10_ga_s0", "dome_10_cmaes_s0"):
        for kind in ("fitness", "footprint", "shell", "profiles", "snapshots"):
            for ext in ("png", "pdf"):
                assert (results / "figures" / stem / f"{kind}.{ext}").stat().st_size > 0
        assert (results / "reference" / f"{stem}.nc").exists()
    assert (results / "figures" / "optimizers.pdf").exists()
    for name in ("table2", "summary"):
        assert (results / "tables" / f"{name}.md").read_text().count("|") > 10
    assert "dome" in (results / "tables" / "summary.csv").read_text()
    for name in ("solvers", "accuracy"):
        for ext in ("nc", "png", "pdf"):
            assert (results / "studies" / name / f"{name}.{ext}").stat().st_size > 0


def test_smoke_study_writes_build_files_and_a_viewer_per_design(smoke):
    results = smoke / "results"
    statuses = json.loads((results / "build" / "status.json").read_text())
    stems = ["hemisphere_10_cmaes_s0", "hemisphere_10_ga_s0", "dome_10_cmaes_s0"]
    assert sorted(s["design"] for s in statuses) == sorted(stems)
    assert any(s["buildable"] for s in statuses)
    index = (results / "build" / "index.md").read_text()
    for s in statuses:
        stem = s["design"]
        assert (results / "viewer" / f"{stem}.html").stat().st_size > 3_000_000
        assert f"| {stem} " in index
        files = [results / "build" / stem / name for name in design_file_names(stem)]
        if s["buildable"]:
            assert all(f.stat().st_size > 0 for f in files)
            assert (results / "build" / stem / f"{stem}_snapshots" / "snapshot_000.vtu").exists()
        else:
            assert not any(f.exists() for f in files) and "did not converge" in index


def test_the_report_holds_every_viewer(smoke):
    run = snakemake("--configfile", SMOKE, "--directory", smoke, "--report", smoke / "report.zip")
    assert run.returncode == 0, run.stderr[-2000:]
    with zipfile.ZipFile(smoke / "report.zip") as report:
        names = [Path(name).name for name in report.namelist()]
    for stem in ("hemisphere_10_cmaes_s0", "hemisphere_10_ga_s0", "dome_10_cmaes_s0"):
        assert f"{stem}.html" in names


def test_rerun_after_success_does_nothing(smoke):
    run = snakemake("-c2", "--configfile", SMOKE, "--directory", smoke)
    assert run.returncode == 0, run.stderr
    assert "Nothing to be done" in run.stdout + run.stderr


def test_changing_one_target_reruns_only_its_chain(smoke, tmp_path):
    config = yaml.safe_load(SMOKE.read_text())
    config["targets"]["dome"]["search"]["cmaes"] = {"sigma0": 0.2}
    changed = tmp_path / "changed.yaml"
    changed.write_text(yaml.safe_dump(config))
    run = snakemake("-n", "-c2", "--configfile", changed, "--directory", smoke)
    assert run.returncode == 0, run.stderr
    jobs = [
        line.split()[1].removeprefix("results/design/")
        for line in run.stdout.splitlines()
        if line.startswith("    output: results/design/")
    ]
    assert jobs and all(j.startswith("dome_") for j in jobs)


def _bad_config(tmp_path, change) -> subprocess.CompletedProcess:
    config = yaml.safe_load(SMOKE.read_text())
    change(config)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(config))
    return snakemake("-c2", "--configfile", path, "--directory", tmp_path)


@pytest.mark.parametrize(
    "change, words",
    [
        (lambda c: c["search"].update(popsize=5), ["popsize", "Additional properties"]),
        (
            lambda c: c["search"]["cmaes"].update(max_evaluations="many"),
            ["max_evaluations", "many"],
        ),
        (lambda c: c["targets"]["dome"].update(rods=[12]), ["rods", "12"]),
        (
            lambda c: c["targets"]["dome"]["surface"].update(
                formula="0.3*cos(pi*sqrt(x**2 + y**2)"
            ),
            ["targets.dome.surface"],
        ),
        (lambda c: c["targets"]["dome"]["search"].update(ga={"population": 3}), ["population"]),
        (lambda c: c.update(run_targets=["dom"]), ["run_targets", "dom"]),
        (
            lambda c: c["targets"]["dome"].update(
                search_by_rods=[{"rods": [14], "search": {"refine": False}}]
            ),
            ["targets.dome.search_by_rods[0].rods", "[14]"],
        ),
        (
            lambda c: c["targets"]["dome"].update(
                search_by_rods=[{"rods": [10], "search": {"cmaes": {"max_evaluations": 0}}}]
            ),
            ["targets.dome.search_by_rods (10 rods).cmaes", "max_evaluations"],
        ),
    ],
    ids=[
        "unknown-key",
        "wrong-type",
        "even-rods-per-direction",
        "bad-formula",
        "unknown-override-key",
        "unknown-target",
        "rods-override-for-unknown-rods",
        "bad-rods-override",
    ],
)
def test_bad_config_fails_before_any_job(tmp_path, change, words):
    run = _bad_config(tmp_path, change)
    output = run.stdout + run.stderr
    assert run.returncode != 0
    for word in words:
        assert word in output, output[-2000:]
    assert not (tmp_path / "results").exists()

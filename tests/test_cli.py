"""Command line: simulate one design, the Table 2 designs, and clean errors on bad input."""

import json
import logging
import subprocess
import sys

import numpy as np
import pytest

from gridshell import cli
from gridshell.cli import simulate as cli_simulate
from gridshell.design.design import paper_reference
from gridshell.design.initial_guess import initial_genes
from gridshell.io import read_dataset
from gridshell.surfaces import PAPER_TARGETS, paper_target

HEMISPHERE = ",".join(str(g) for g in paper_reference()["table2_optimal_chromosomes"]["hemisphere"])


def test_simulate_writes_a_readable_dataset(tmp_path, capsys):
    out = tmp_path / "sim.nc"
    code = cli.main(
        [
            "simulate",
            "--target",
            "hemisphere",
            "--rods",
            "10",
            "--genes",
            HEMISPHERE,
            "--nodes-per-cell",
            "2",
            "--snapshots",
            "0,1",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "converged: yes" in text and "fitness (eq. 22)" in text and str(out) in text
    ds = read_dataset(out)
    assert ds.attrs["target_name"] == "hemisphere"
    assert ds.sizes["snapshot"] == 2
    np.testing.assert_allclose(ds.genes.values, [float(g) for g in HEMISPHERE.split(",")])


def test_simulate_without_genes_uses_the_area_based_guess(tmp_path, capsys):
    out = tmp_path / "guess.nc"
    assert (
        cli.main(
            ["simulate", "--target", "semi-ellipsoid", "--nodes-per-cell", "2", "--out", str(out)]
        )
        == 0
    )
    capsys.readouterr()
    ds = read_dataset(out)
    np.testing.assert_allclose(ds.genes.values, initial_genes(paper_target("semi-ellipsoid"), 5))


def test_paper_table2_prints_four_rows_and_writes_four_datasets_and_the_table(tmp_path, capsys):
    assert (
        cli.main(
            ["simulate", "--paper-table2", "--nodes-per-cell", "2", "--out-dir", str(tmp_path)]
        )
        == 0
    )
    lines = capsys.readouterr().out.splitlines()
    rows = [line for line in lines if line.split() and line.split()[0] in PAPER_TARGETS]
    assert [row.split()[0] for row in rows] == list(PAPER_TARGETS)
    assert "paper fitness" in lines[0] and "mean dist [mm]" in lines[0]
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written == sorted([*(f"{n}.nc" for n in PAPER_TARGETS), "table2.md"])


@pytest.mark.parametrize(
    "argv, named",
    [
        (["--target", "hemisphere", "--genes", "0.78,abc,0.3,0.6,0.5,0.6"], "'abc'"),
        (["--target", "hemisphere", "--genes", "0.78,0.74,nan,0.69,0.51,0.65"], "'nan'"),
        (["--target", "hemisphere", "--genes", "0.78,0.74"], "got 2"),
        (["--target", "cylinder"], "'cylinder'"),
        (["--target", "hemisphere", "--rods", "12"], "12"),
        (["--target", "hemisphere", "--snapshots", "0,x"], "'x'"),
        (["--target", "hemisphere", "--nodes-per-cell", "0"], "'0'"),
        (["--paper-table2", "--genes", HEMISPHERE], "--genes"),
        (["--target", "hemisphere", "--out-dir", "somewhere"], "--out-dir"),
        (["--target", "hemisphere", "--out", "no/such/folder/sim.nc"], "'no/such/folder'"),
    ],
)
def test_bad_input_exits_2_with_a_message(argv, named, capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main(["simulate", *argv])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert named in err.splitlines()[-1] and "Traceback" not in err


def test_python_dash_m_runs_the_cli():
    done = subprocess.run(
        [sys.executable, "-m", "gridshell", "simulate", "--target", "torus"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2
    assert done.stderr.strip() == (
        "gridshell simulate: error: unknown paper target 'torus' "
        "(valid: hemisphere, paraboloid, gaussian, semi-ellipsoid)"
    )


def test_simulate_with_imperfections_lists_the_equilibria(tmp_path, capsys):
    out = tmp_path / "eq.nc"
    assert (
        cli.main(
            [
                "simulate",
                "--target",
                "gaussian",
                "--nodes-per-cell",
                "2",
                "--imperfections",
                "2",
                "--seed",
                "0",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "stable equilibria found:" in text and "branch selected by: upward bias" in text
    assert "default result: equilibrium #" in text and "reached by" in text
    records = json.loads(read_dataset(out).attrs["equilibria"])
    assert sum(r["default"] for r in records) == 1 and len(records) >= 2
    assert len({round(r["energy"], 3) for r in records}) >= 2  # multistable, see suite


@pytest.mark.parametrize(
    "argv, named",
    [
        (["--target", "hemisphere", "--seed", "3"], "--seed"),
        (["--target", "hemisphere", "--imperfections", "-1"], "--imperfections"),
        (["--paper-table2", "--imperfections", "2"], "--imperfections"),
    ],
)
def test_bad_imperfection_options_exit_2(argv, named, capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main(["simulate", *argv])
    assert stop.value.code == 2
    assert named in capsys.readouterr().err.splitlines()[-1]


def test_log_records_go_to_stderr_warnings_by_default_info_with_verbose(monkeypatch, capsys):
    def command(args):
        log = logging.getLogger("gridshell.optimize.run")
        log.info("an event")
        log.warning("a warning")
        print("result")
        return 0

    monkeypatch.setattr(cli_simulate, "cmd_simulate", command)
    handlers = list(logging.getLogger().handlers)
    assert cli.main(["simulate", "--target", "hemisphere"]) == 0
    quiet = capsys.readouterr()
    assert quiet.out == "result\n"
    assert "a warning" in quiet.err and "an event" not in quiet.err
    assert cli.main(["-v", "simulate", "--target", "hemisphere"]) == 0
    verbose = capsys.readouterr()
    assert verbose.out == "result\n"
    assert "INFO gridshell.optimize.run: an event" in verbose.err
    assert logging.getLogger().handlers == handlers  # main() leaves logging as it found it
    assert "--verbose" in cli.build_parser().format_help()


DOME = 'surface: {formula: "0.3*cos(pi*sqrt(x**2 + y**2))", a: 0.5, b: 0.5}\nname: dome\n'


def test_simulate_a_target_file_with_a_timber_lath(tmp_path, capsys):
    """A formula target from a YAML file and the timber-lath preset with a wider lath: the
    rectangle takes the full model, and the dataset records the rod and its utilisation."""
    target = tmp_path / "dome.yaml"
    target.write_text(DOME)
    out = tmp_path / "dome.nc"
    argv = ["simulate", "--target-file", str(target), "--nodes-per-cell", "2", "--out", str(out)]
    rod = ["--rod", "timber-lath", "--rod-set", "width=0.0012", "--max-total-iterations", "2000"]
    assert cli.main([*argv, *rod]) == 0
    capsys.readouterr()
    ds = read_dataset(out)
    assert ds.attrs["target_name"] == "dome" and ds.attrs["target_kind"] == "formula"
    assert ds.attrs["model"] == "full" and "rectangle" in ds.attrs["model_reason"]
    assert json.loads(ds.attrs["section"])["width"] == 0.0012
    assert ds.attrs["section_description"].startswith("rectangle 1.2 x 0.5 mm")
    assert float(ds.max_utilisation) == ds.edge_utilisation.values.max()


def test_a_json_target_file_takes_paper_parameter_overrides(tmp_path, capsys):
    target = tmp_path / "flat.json"
    target.write_text(json.dumps({"surface": {"kind": "paraboloid", "h_P": 0.2}}))
    out = tmp_path / "flat.nc"
    argv = ["simulate", "--target-file", str(target), "--nodes-per-cell", "2", "--out", str(out)]
    assert cli.main(argv) == 0
    capsys.readouterr()
    ds = read_dataset(out)
    assert ds.attrs["target_name"] == "flat" and json.loads(ds.attrs["target_params"])["h_P"] == 0.2


@pytest.mark.parametrize(
    "content, named",
    [
        (None, "does not exist"),
        ("surface: [unclosed", "not YAML or JSON"),
        ("kind: hemisphere\n", "needs a 'surface' mapping"),
        ("surface: {kind: hemisphere}\ncolour: red\n", "unknown keys ['colour']"),
        ("surface: {kind: cylinder}\n", "key surface: target 'bad': unknown kind 'cylinder'"),
        ('surface: {formula: "0.3", a: 0.5, b: 0.5}\n', "key surface"),
    ],
)
def test_bad_target_files_exit_2_naming_the_file_and_key(tmp_path, content, named, capsys):
    path = tmp_path / "bad.yaml"
    if content is not None:
        path.write_text(content)
    with pytest.raises(SystemExit) as stop:
        cli.main(["simulate", "--target-file", str(path)])
    assert stop.value.code == 2
    err = capsys.readouterr().err.splitlines()[-1]
    assert named in err and str(path) in err


@pytest.mark.parametrize(
    "argv, named",
    [
        (["--rod", "steel"], "invalid choice: 'steel'"),
        (["--rod-set", "width=-0.001", "--rod", "timber-lath"], "width must be a positive"),
        (["--rod-set", "colour=1"], "rod.colour: unknown key"),
        (["--rod-set", "width"], "'width' is not KEY=VALUE"),
        (["--rod-set", "radius=big"], "radius='big' is not a number"),
        (["--target-file", "x.yaml"], "not allowed with argument --target"),
    ],
)
def test_bad_rods_exit_2_naming_the_key(argv, named, capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main(["simulate", "--target", "hemisphere", *argv])
    assert stop.value.code == 2
    assert named in capsys.readouterr().err.splitlines()[-1]


def test_design_a_target_file_under_a_utilisation_limit(tmp_path, capsys):
    target = tmp_path / "dome.yaml"
    target.write_text(DOME)
    out = tmp_path / "dome_design.nc"
    argv = ["design", "--target-file", str(target), "--optimizer", "cmaes"]
    budget = ["--max-evaluations", "2", "--nodes-per-cell", "2", "--out", str(out)]
    assert cli.main([*argv, *budget, "--rod", "paper-rod", "--utilisation-limit", "5"]) == 0
    assert "dome" in capsys.readouterr().out
    assert read_dataset(out).attrs["target_name"] == "dome"
    with pytest.raises(SystemExit) as stop:
        cli.main([*argv, *budget, "--utilisation-limit", "1", "--overwrite"])
    assert stop.value.code == 2
    assert "utilisation_limit needs a rod with design strengths" in capsys.readouterr().err

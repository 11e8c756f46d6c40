"""``gridshell cutlist | export | view`` on result files: the files appear, a failed result
is refused naming the file and the reason, with exit code 2 and nothing written."""

from dataclasses import replace

import pytest

import gridshell as gs
from gridshell import cli
from gridshell.io import simulation_dataset, write_dataset
from gridshell.solvers.static import StaticSettings


def result_file(folder, name, **settings):
    design = gs.paper_design(name)
    s = gs.SimulationSettings(nodes_per_cell=2, snapshots=(0.0, 1.0), **settings)
    return write_dataset(simulation_dataset(gs.simulate(design, s), design, s), folder / "r.nc")


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    return result_file(tmp_path_factory.mktemp("good"), "hemisphere")


@pytest.fixture(scope="module")
def failed(tmp_path_factory):
    static = replace(StaticSettings(), max_total_iterations=2)
    return result_file(tmp_path_factory.mktemp("failed"), "gaussian", static=static)


def test_cutlist_prints_markdown_or_writes_the_files(good, tmp_path, capsys):
    assert cli.main(["cutlist", str(good)]) == 0
    assert "## Crossings" in capsys.readouterr().out
    assert cli.main(["cutlist", str(good), "--out", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "cutlist.md",
        "cutlist_crossings.csv",
        "cutlist_rods.csv",
    ]


@pytest.mark.parametrize("fmt", ["3dm", "obj", "json", "vtu"])
def test_export_writes_the_format(good, tmp_path, capsys, fmt):
    out = tmp_path / f"design.{fmt}"
    assert cli.main(["export", str(good), "--to", fmt, "--out", str(out)]) == 0
    assert out.stat().st_size > 0 and str(out) in capsys.readouterr().out


def test_view_writes_one_html_file(good, tmp_path):
    assert cli.main(["view", str(good), "--out", str(tmp_path / "v.html")]) == 0
    assert [p.name for p in tmp_path.iterdir()] == ["v.html"]


@pytest.mark.parametrize(
    "argv",
    [["cutlist", "{f}", "--out", "{d}"], ["export", "{f}", "--to", "json", "--out", "{d}/x"]],
)
def test_a_failed_result_is_refused_and_nothing_is_written(failed, tmp_path, capsys, argv):
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as stop:
        cli.main([a.format(f=failed, d=out) for a in argv])
    assert stop.value.code == 2
    message = capsys.readouterr().err
    assert f"{failed}: the simulation did not converge (gave up" in message
    assert "nothing written" in message
    assert not out.exists()


def test_a_missing_file_is_named(tmp_path, capsys):
    with pytest.raises(SystemExit):
        cli.main(["export", str(tmp_path / "none.nc"), "--to", "obj"])
    assert "none.nc: no such file" in capsys.readouterr().err

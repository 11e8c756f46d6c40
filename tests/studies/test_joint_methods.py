"""The Fig. 9 solver study: the quick subset runs end to end and writes its dataset and figure."""

import numpy as np
import pytest

from gridshell.cli import main
from gridshell.io import read_dataset
from gridshell.reporting.joint_method_plots import plot_solver_study
from gridshell.studies.joint_methods import (
    FAILED,
    OUTCOMES,
    WRONG,
    SolverStudy,
    study_table,
)


@pytest.fixture(scope="module")
def quick_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    assert main(["study", "solvers", "--quick", "--workers", "1", "--out-dir", str(out)]) == 0
    return out


def test_quick_study_writes_dataset_and_figure(quick_study, capsys):
    for name in ("solvers.nc", "solvers.png", "solvers.pdf"):
        assert (quick_study / name).stat().st_size > 0
    ds = read_dataset(quick_study / "solvers.nc")
    assert set(ds.outcome.dims) == {"method", "k_s", "dt", "discretisation"}
    assert ds.outcome.attrs["flag_meanings"].split() == list(OUTCOMES)
    for name in list(ds.data_vars) + list(ds.coords):
        assert {"units", "long_name"} <= set(ds[name].attrs), name
    outcome = {m: OUTCOMES[int(ds.outcome.sel({"method": m}).max())] for m in ds.method.values}
    assert outcome == {
        "spring-explicit": "failed",
        "spring-implicit": "correct",
        "shared": "correct",
    }
    assert np.all(ds.wall_time > 0) and float(ds.total_wall_time) > 0
    assert (
        int(ds.dofs.sel({"method": "spring-implicit"}).max()) == int(ds.reference_dofs[0]) + 3 * 25
    )  # 25 crossings, 3 DOFs more each


def test_table_and_figure_show_every_outcome(quick_study):
    ds = read_dataset(quick_study / "solvers.nc")
    ds["outcome"][{"method": 0}] = WRONG  # exercise the hatched bar
    ds["outcome"][{"method": 1}] = FAILED
    table = study_table(ds)
    assert list(table.outcome) == ["wrong", "failed", "correct"]
    assert plot_solver_study(ds).axes


def test_study_rejects_unknown_methods():
    with pytest.raises(ValueError, match="glue"):
        SolverStudy(methods=("glue",))

"""The pipeline's build step: a status per final design, every file of a buildable one, and
an index that gives the reason where nothing was built."""

import json

import pytest

from gridshell.build import (
    build_index,
    build_status,
    design_file_names,
    write_design_files,
    write_status,
)
from gridshell.reporting.result_fields import NotDeployedError


def test_a_converged_design_gets_every_file(hemisphere, tmp_path):
    path, ds = hemisphere
    status = build_status(ds, path)
    assert status["buildable"] and status["reason"] == "" and status["design"] == path.stem
    written = write_design_files(ds, path, tmp_path)
    expected = {tmp_path / name for name in design_file_names(path.stem)}
    snapshots = {tmp_path / f"{path.stem}_snapshots" / f"snapshot_{k:03d}.vtu" for k in range(3)}
    assert set(written) == expected | snapshots


def test_a_failed_design_gets_a_reason_and_no_file(unconverged, hemisphere, tmp_path):
    path, ds = unconverged
    status = build_status(ds, path)
    assert not status["buildable"] and "did not converge (gave up" in status["reason"]
    with pytest.raises(NotDeployedError):
        write_design_files(ds, path, tmp_path / "out")
    assert not (tmp_path / "out").exists()
    good = build_status(hemisphere[1], hemisphere[0])
    write_status([good, status], tmp_path / "status.json")
    assert json.loads((tmp_path / "status.json").read_text()) == [good, status]
    index = build_index([good, status])
    assert f"not built: {status['reason']}" in index
    assert f"[.3dm]({good['design']}/{good['design']}.3dm)" in index

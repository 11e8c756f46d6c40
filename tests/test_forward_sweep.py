"""The convergence sweep's pieces (benchmarks/forward_sweep.py): designs read back from
simulation datasets, the branch distance, the cells and verdicts."""

import sys
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import gridshell as gs
from gridshell.io import simulation_dataset, write_dataset
from gridshell.mechanics.symmetry import symmetry_group

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import forward_sweep


@pytest.fixture(scope="module")
def solves():
    """The Table 2 hemisphere plain at 2 and nested from 2 at 4 edges per cell."""
    design = gs.paper_design("hemisphere")
    coarse = gs.simulate(design, gs.SimulationSettings(nodes_per_cell=2))
    settings = gs.SimulationSettings(nodes_per_cell=4, coarse_nodes_per_cell=2)
    return design, settings, coarse, gs.simulate(design, settings, coarse=coarse)


def test_study_designs_round_trip(tmp_path, solves):
    design, settings, _, fine = solves
    write_dataset(simulation_dataset(fine, design, settings), tmp_path / "hemisphere_10.nc")
    history = xr.Dataset({"genes": (("generation", "gene"), np.zeros((2, 3)))}, attrs={"rods": 10})
    write_dataset(history, tmp_path / "history.nc")  # not a simulation dataset: skipped
    [(label, read)] = forward_sweep.study_designs(tmp_path)
    assert label == "hemisphere_10"
    assert read.n == design.n and read.final_angle_reading == design.final_angle_reading
    assert read.target.name == design.target.name and read.target.params == design.target.params
    np.testing.assert_array_equal(read.genes, design.genes)
    with pytest.raises(ValueError, match="no simulation dataset"):
        forward_sweep.study_designs(tmp_path / "empty")


def test_branch_distance_is_symmetric_and_mirror_blind(solves):
    _, _, coarse, fine = solves
    d = forward_sweep.branch_distance(coarse, fine)
    assert 1e-5 < d < 0.02  # discretisation error of the 2-edge solve, not zero
    assert forward_sweep.branch_distance(fine, coarse) == d
    assert forward_sweep.branch_distance(fine, fine) == 0.0
    g, perm = symmetry_group(fine.network)[1]
    node = int(np.flatnonzero(perm != np.arange(len(perm)))[0])
    bumped = fine.positions.copy()
    bumped[node] += [0.03, 0.0, 0.05]  # an asymmetric state and its mirror twin
    mirrored = np.empty_like(bumped)
    mirrored[perm] = bumped @ g.T
    state = SimpleNamespace(network=fine.network, positions=bumped)
    twin = SimpleNamespace(network=fine.network, positions=mirrored)
    assert np.linalg.norm(mirrored - bumped, axis=1).max() > 0.05
    assert forward_sweep.branch_distance(twin, state) < 1e-12
    lifted = fine.positions + np.array([0.0, 0.0, 0.05])
    shifted = SimpleNamespace(network=fine.network, positions=lifted)
    assert forward_sweep.branch_distance(shifted, fine) == pytest.approx(0.05)


def test_cells_and_verdicts():
    rows = pd.DataFrame(
        [
            ("reference", 2, "ok", "other", 90.0, 150.0, np.nan),
            ("reference", 4, "ok", "same", 0.0, 0.0, np.nan),
            ("reference", 8, "ok", "same", 3.0, np.nan, 3.0),
            ("reference", 16, "ok", "jump", 40.0, np.nan, 38.0),
            ("reference", 32, "failed", "undecided", np.nan, np.nan, np.nan),
            ("plain", 8, "unstable", "same", 3.0, 0.0, np.nan),
        ],
        columns=["solve", "edges_per_cell", "status", "branch", "to_4_mm", "same_resolution_mm",
                 "increment_mm"],
    )  # fmt: skip
    cells = [forward_sweep.cell(r) for r in rows.itertuples()]
    assert cells == ["other 150", "ok", "ok 3", "jump 38", "failed", "unstable"]
    assert forward_sweep.verdict(rows) == "other at 2; jump at 16; failed at 32"
    assert forward_sweep.verdict(rows.iloc[[1, 2, 5]]) == "ok"


def test_chained_distance_finds_one_equilibrium_from_both_resolutions():
    """At 16 edges per cell the 8-edge state re-equilibrated is the reference path's state at 16
    (to the Newton tolerance); at 8 there is nothing to chain (both are one solve); a state
    displaced by 5 cm is reported as that far."""
    design = gs.paper_design("hemisphere")
    settings = gs.SimulationSettings
    base = gs.simulate(design, settings(nodes_per_cell=4))
    path = {4: base}
    for k in (8, 16):
        path[k] = gs.simulate(
            design, settings(nodes_per_cell=k, coarse_nodes_per_cell=4), coarse=base
        )
    assert np.isnan(forward_sweep.chained_distance(design, path, 8))
    assert forward_sweep.chained_distance(design, path, 16) < 1e-6
    moved = dict(path)
    moved[16] = replace(path[16], positions=path[16].positions + np.array([0.0, 0.0, 0.05]))
    assert forward_sweep.chained_distance(design, moved, 16) == pytest.approx(0.05)

"""Figure parts: snapshot labels, readable 3D boxes, utilisation colours, unconverged designs."""

import dataclasses

import matplotlib.pyplot as plt
import numpy as np
import pytest
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from gridshell.design.design import paper_design
from gridshell.io import simulation_dataset
from gridshell.mechanics.presets import PRESETS
from gridshell.reporting import figure_parts, figures
from gridshell.simulation import SimulationSettings, simulate
from gridshell.solvers.static import StaticSettings

SETTINGS = SimulationSettings(
    nodes_per_cell=2, snapshots=(0.0, 0.1, 0.2, 1.0), section=PRESETS["paper-rod"].section
)


@pytest.fixture(scope="module")
def rated():
    design = paper_design("hemisphere")
    return simulation_dataset(simulate(design, SETTINGS), design, SETTINGS)


@pytest.fixture(scope="module")
def failed():
    design = paper_design("hemisphere")
    settings = dataclasses.replace(SETTINGS, static=StaticSettings(max_total_iterations=2))
    return simulation_dataset(simulate(design, settings), design, settings)


def test_snapshots_of_one_state_share_a_panel_and_keep_their_values(rated):
    """The first continuation step passes both 0.1 and 0.2: one panel, both values named."""
    groups = figure_parts.snapshot_groups(rated)
    labels = [label for _, label in groups]
    assert labels == ["lambda = 0", "lambda = 0.1, 0.2 (one step)", "lambda = 1"]
    three = rated.copy(deep=True)
    values = np.array([0.0, 0.125, 0.1251, 1.0])
    three["snapshot_parameter"] = three.snapshot_parameter.copy(data=values)
    three["snapshot_positions"].values[2] += 1e-3
    assert [label for _, label in figure_parts.snapshot_groups(three)][1:3] == [
        "lambda = 0.125",
        "lambda = 0.1251",
    ]
    twice = three.copy(deep=True)
    twice["snapshot_parameter"] = twice.snapshot_parameter.copy(data=[0.0, 0.2, 0.2, 1.0])
    groups = figure_parts.snapshot_groups(twice)
    assert [label for _, label in groups] == [
        "lambda = 0",
        "lambda = 0.2 (2 states recorded, last shown)",
        "lambda = 1",
    ]
    np.testing.assert_array_equal(groups[1][0], twice.snapshot_positions.values[2])


def test_a_flat_grid_gets_a_readable_z_axis(rated):
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    flat = rated.rest_positions.values
    figure_parts.box_3d(ax, flat)
    low, high = ax.get_zlim()
    width = np.ptp(flat[:, 0])
    assert high - low >= figure_parts.MIN_Z_FRACTION * width * (1 - 1e-9)
    assert len(ax.get_zticks()) <= 5
    plt.close(fig)


def test_rods_are_coloured_by_their_utilisation(rated):
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    figure_parts.draw_rods(ax, rated, rated.positions.values, "b", figures.rod_nodes(rated), True)
    (lines,) = [c for c in ax.collections if isinstance(c, Line3DCollection)]
    u = rated.edge_utilisation.values
    colours = lines.get_colors()
    assert len(colours) == len(u)
    order = np.argsort(u)  # plasma gets brighter with utilisation
    assert colours[order[-1]][:3].sum() > colours[order[0]][:3].sum()
    plt.close(fig)


def test_a_design_that_did_not_converge_is_drawn_as_such(tmp_path, failed, rated):
    assert not int(failed.converged)
    assert figure_parts.failure_text(failed).startswith("did not converge: gave up at lambda")
    written = [
        figures.shell(failed, tmp_path / "shell.png"),
        figures.profiles(failed, tmp_path / "profiles.png"),
        figures.snapshots(failed, tmp_path / "snapshots.png"),
        figures.rod_study([rated, failed], tmp_path / "rods.png"),
        figures.shell(rated, tmp_path / "rated.png"),
    ]
    assert all(p.stat().st_size > 1000 for paths in written for p in paths)

"""Result dataset: CF metadata, no NaN, provenance, netCDF round trip and atomic writes."""

import dataclasses
import hashlib
import json
from datetime import datetime

import numpy as np
import pytest
import xarray as xr

from gridshell.design.design import paper_design
from gridshell.io import read_dataset, simulation_dataset, to_json, write_dataset
from gridshell.mechanics.presets import PRESETS
from gridshell.reporting.summary import result_summary
from gridshell.simulation import SimulationSettings, simulate
from gridshell.solvers.stability import StabilityCertificate

SETTINGS = SimulationSettings(nodes_per_cell=2, snapshots=(0.0, 0.5, 1.0), smallest_eigenvalue=True)


@pytest.fixture(scope="module")
def run():
    design = paper_design("hemisphere")
    return simulate(design, SETTINGS), design


@pytest.fixture(scope="module")
def ds(run):
    result, design = run
    return simulation_dataset(result, design, SETTINGS)


def test_every_variable_and_coordinate_has_units_and_long_name(ds):
    for name, var in ds.variables.items():
        assert isinstance(var.attrs.get("units"), str) and var.attrs["units"], name
        assert isinstance(var.attrs.get("long_name"), str) and var.attrs["long_name"], name


def test_no_nan_anywhere(ds):
    for name, var in ds.variables.items():
        if np.issubdtype(var.dtype, np.number):
            assert not np.isnan(var.values).any(), name


def test_content_matches_the_result(ds, run):
    result, design = run
    net = result.network
    assert ds.sizes["node"] == net.n_nodes and ds.sizes["edge"] == net.n_edges
    assert ds.sizes["rod"] == 2 * design.n and ds.sizes["snapshot"] == 3
    assert list(ds.xyz.values) == ["x", "y", "z"]
    assert list(ds.gene.values) == design.gene_names
    assert ds.genes.attrs["gene_units"] == "m m rad rad rad rad"
    np.testing.assert_array_equal(ds.positions.values, result.positions)
    np.testing.assert_array_equal(ds.edge_nodes.values, net.edges)
    assert int(ds.is_fixed.sum()) == len(net.fixed_nodes)
    assert int(ds.is_crossing.sum()) == len(net.crossing_nodes)
    ends = np.array([[r[0], r[-1]] for r in net.rods])
    np.testing.assert_array_equal(ds.rod_end_final.values, result.positions[ends])
    np.testing.assert_allclose(
        ds.rod_end_initial.values[..., :2], [rod.footprint_ends for rod in design.layout.rods]
    )
    assert int(ds.converged) == int(result.converged)
    assert float(ds.fitness) == result.fit.fitness
    assert float(ds.station_fitness) == result.fit.station_fitness
    assert float(ds.station_max_distance) == result.fit.station_max_distance
    assert float(ds.station_mean_distance_rel) == result.fit.station_mean_distance_rel
    assert int(ds.rod_loop) == int(result.fit.loop)
    assert ds.fitness.attrs["units"] == "m"  # hemisphere Gamma is in m², R_eq in m
    assert ds.snapshot_parameter.attrs["units"] == "1"
    np.testing.assert_array_equal(ds.snapshot_parameter.values, [0.0, 0.5, 1.0])
    assert "min_eigenvalue" in ds


def test_dynamic_snapshots_are_times(run):
    result, design = run
    ds = simulation_dataset(result, design, dataclasses.replace(SETTINGS, solver="dynamic"))
    assert ds.snapshot_parameter.attrs["units"] == "s"


def test_undefined_quantities_are_omitted_not_nan(run):
    result, design = run
    bare = dataclasses.replace(
        result, fit=None, snapshots=[], stability=StabilityCertificate(True, "test", None)
    )
    ds = simulation_dataset(bare, design, SETTINGS)
    for name in (
        "fitness",
        "fitness_printed_req",
        "mean_distance",
        "max_distance",
        "mean_distance_rel",
        "max_distance_rel",
        "min_eigenvalue",
        "snapshot_positions",
        "snapshot_parameter",
    ):
        assert name not in ds.variables
    assert "snapshot" not in ds.dims
    assert "fitness: no target" in result_summary(ds)


def test_provenance_attributes(ds, run):
    _, design = run
    attrs = ds.attrs
    for key in (
        "Conventions",
        "title",
        "history",
        "source",
        "gridshell_version",
        "numpy_version",
        "scipy_version",
        "numba_version",
        "xarray_version",
        "target_name",
        "target_kind",
        "target_params",
        "boundary_semi_axes",
        "rods_per_direction",
        "final_angle_reading",
        "model",
        "model_reason",
        "solver",
        "reason",
        "stability_method",
        "merged_ends",
        "constraint_report",
        "reachability",
        "settings",
        "settings_sha256",
    ):
        assert key in attrs, key
    assert attrs["Conventions"] == "CF-1.8"
    stamp, command = attrs["history"].split(" ", 1)
    assert datetime.fromisoformat(stamp).tzinfo is not None and command == "gridshell simulate"
    assert "target_formula" not in attrs
    for value in attrs.values():
        assert isinstance(value, (str, int, float, np.integer, np.floating)), value
        assert not isinstance(value, bool)
    settings = json.loads(attrs["settings"])
    assert settings["nodes_per_cell"] == 2 and settings["snapshots"] == [0.0, 0.5, 1.0]
    assert settings == json.loads(to_json(SETTINGS.as_dict()))
    assert attrs["settings_sha256"] == hashlib.sha256(attrs["settings"].encode()).hexdigest()
    assert json.loads(attrs["target_params"]) == {"r_F": 0.5}
    assert json.loads(attrs["boundary_semi_axes"]) == [design.target.a, design.target.b]
    assert json.loads(attrs["merged_ends"]) == list(run[0].network.merged_ends)


def test_netcdf_round_trip(ds, tmp_path):
    path = write_dataset(ds, tmp_path / "sim.nc")
    back = read_dataset(path)
    xr.testing.assert_identical(back, ds)
    assert back.attrs == ds.attrs
    path.unlink()  # read_dataset closed the file and kept the data
    assert float(back.wall_time) == float(ds.wall_time)


def test_atomic_write_keeps_old_file_and_leaves_no_temp(ds, tmp_path):
    path = tmp_path / "sim.nc"
    write_dataset(ds, path)
    assert [p.name for p in tmp_path.iterdir()] == ["sim.nc"]
    broken = ds.assign_attrs(bad={"dict": "not allowed in netCDF"})
    with pytest.raises(TypeError):
        write_dataset(broken, path)
    assert [p.name for p in tmp_path.iterdir()] == ["sim.nc"]
    xr.testing.assert_identical(read_dataset(path), ds)


def test_summary_names_the_key_figures(ds):
    text = result_summary(ds)
    for word in (
        "converged: yes",
        "iterations",
        "residual",
        "fitness (eq. 22)",
        "distance to target",
        "on stations: fitness",
        "rod loop:",
        "max |axial strain|",
        "min z",
        "stable",
        "wall time",
        "DOFs",
        "model: centreline",
    ):
        assert word in text, word
    assert len(text.splitlines()) <= 24


def test_dataset_records_what_selected_the_branch(ds, run):
    result, _ = run
    assert ds.attrs["selection"] == result.selection
    assert ds.attrs["selection"].startswith("upward bias gravity 9.81 m/s^2")
    assert f"branch selected by: {result.selection}" in result_summary(ds)


def test_stresses_and_utilisation_are_stored_where_the_section_has_strengths(ds, run):
    """The default Section has no design strength: stresses only; the paper-rod preset adds
    utilisation per edge and rod, and the section as JSON."""
    result, design = run
    assert "edge_utilisation" not in ds and "max_utilisation" not in ds
    np.testing.assert_array_equal(ds.edge_bending_stress.values, result.stresses.bending)
    assert ds.edge_axial_stress.attrs["units"] == "Pa"
    settings = dataclasses.replace(SETTINGS, section=PRESETS["paper-rod"].section)
    rated = simulation_dataset(simulate(design, settings), design, settings)
    u = rated.edge_utilisation.values
    assert float(rated.max_utilisation) == u.max()
    edges = rated.rod_max_utilisation_edge.values
    np.testing.assert_array_equal(rated.edge_rod.values[edges], np.arange(rated.sizes["rod"]))
    np.testing.assert_array_equal(rated.rod_max_utilisation.values, u[edges])
    assert json.loads(rated.attrs["section"])["bending_strength"] == 1e7
    assert (rated.rod_min_bending_radius.values > 0).all()

"""The cut list holds the flat grid: rebuilt from its CSV files alone (rod ends, lengths,
crossing stations, with the simulation's edges per cell), the grid is the dataset's network."""

import itertools
import json
import math

import numpy as np
import pandas as pd
import pytest
from scipy.spatial import cKDTree

from gridshell.build import CUT_LIST_FILES, cut_list, write_cut_list
from gridshell.reporting.result_fields import NotDeployedError

TOL = 2e-6  # m: the CSV files keep micrometres


def rebuild_flat_grid(rods: pd.DataFrame, crossings: pd.DataFrame, per_cell: int, merge: float):
    """Nodes (N, 3) and edges (pairs of node indices) of the flat grid described by a cut list,
    discretised as the network's documented rule says: ``per_cell`` edges per grid cell, the end
    segments in proportion (at least one edge), an end closer than ``merge`` edges to its
    crossing merged into it."""
    start = rods[["start_footprint_x_m", "start_footprint_y_m"]].to_numpy()
    end = rods[["end_footprint_x_m", "end_footprint_y_m"]].to_numpy()
    length = rods.flat_length_m.to_numpy()
    np.testing.assert_allclose(np.linalg.norm(end - start, axis=1), length, atol=TOL)
    unit = (end - start) / length[:, None]

    def point(rod, station):
        return np.append(start[rod] + station * unit[rod], 0.0)

    nodes, crossing_node = [], {}
    for c in crossings.itertuples():
        p = point(c.rod_a, c.station_a_m)
        np.testing.assert_allclose(point(c.rod_b, c.station_b_m), p, atol=TOL)
        crossing_node[c.crossing] = len(nodes)
        nodes.append(p)
    cell = {}  # family -> spacing of the crossings along its rods, m
    for family, group in rods.groupby("family"):
        gaps = [np.diff([float(s) for s in t.split(";")]) for t in group.crossing_stations]
        cell[family] = float(np.median(np.concatenate(gaps)))
    edges, fixed = [], set()
    for r in rods.itertuples():
        edge = cell[r.family] / per_cell
        ids = [int(i) for i in r.crossing_ids.split(";")]
        stations = [
            (float(s), crossing_node[i])
            for s, i in zip(r.crossing_stations.split(";"), ids, strict=True)
        ]
        for side in (0, 1):
            along = 0.0 if side == 0 else r.flat_length_m
            nearest = stations[0] if side == 0 else stations[-1]
            if abs(along - nearest[0]) < merge * edge and nearest[1] not in fixed:
                fixed.add(nearest[1])
                continue
            nodes.append(point(r.rod, along))
            fixed.add(len(nodes) - 1)
            stations.insert(0 if side == 0 else len(stations), (along, len(nodes) - 1))
        chain = [stations[0][1]]
        for (s0, _), (s1, n1) in itertools.pairwise(stations):
            # stations are kept to micrometres: a whole cell may read 4.00001 edges long
            count = max(1, math.ceil((s1 - s0) / edge - 1e-4))
            for s in np.linspace(s0, s1, count + 1)[1:-1]:
                nodes.append(point(r.rod, s))
                chain.append(len(nodes) - 1)
            chain.append(n1)
        edges += list(itertools.pairwise(chain))
    return np.array(nodes), edges


@pytest.mark.parametrize("case", ["hemisphere", "merged_ends", "spring_joints"])
def test_the_cut_list_alone_rebuilds_the_network(case, request, tmp_path):
    path, ds = request.getfixturevalue(case)
    written = write_cut_list(cut_list(ds, path), tmp_path)
    assert [p.name for p in written] == list(CUT_LIST_FILES)
    rods = pd.read_csv(tmp_path / "cutlist_rods.csv")
    crossings = pd.read_csv(tmp_path / "cutlist_crossings.csv")
    settings = json.loads(ds.attrs["settings"])
    nodes, edges = rebuild_flat_grid(
        rods, crossings, settings["nodes_per_cell"], settings["min_end_fraction"]
    )
    rest = ds.rest_positions.values
    if settings["joint"] != "shared":  # two dataset nodes per crossing: one rebuilt node
        rest = np.unique(np.round(rest, 9), axis=0)
    assert len(nodes) == len(rest)
    distance, match = cKDTree(nodes).query(rest)
    assert distance.max() < TOL and len(set(match)) == len(rest)  # one to one
    to_rebuilt = cKDTree(nodes).query(ds.rest_positions.values)[1]
    dataset_edges = {frozenset(to_rebuilt[e]) for e in ds.edge_nodes.values}
    assert {frozenset(e) for e in edges} == dataset_edges
    assert len(edges) == ds.sizes["edge"]


def test_crossings_carry_both_rods_stations_and_deployed_positions(hemisphere):
    path, ds = hemisphere
    cut = cut_list(ds, path)
    crossing_nodes = np.flatnonzero(ds.is_crossing.values)
    assert len(cut.crossings) == len(crossing_nodes) == 25
    deployed = cut.crossings[["x_m", "y_m", "z_m"]].to_numpy()
    distance, _ = cKDTree(ds.positions.values[crossing_nodes]).query(deployed)
    assert distance.max() < 1e-12
    assert (cut.crossings.rod_a < 5).all() and (cut.crossings.rod_b >= 5).all()  # x rod first
    finals = cut.rods[["end_boundary_x_m", "end_boundary_y_m"]].to_numpy()
    a, b = json.loads(ds.attrs["boundary_semi_axes"])
    np.testing.assert_allclose((finals[:, 0] / a) ** 2 + (finals[:, 1] / b) ** 2, 1.0)
    text = cut.markdown()
    for row in cut.rods.itertuples():
        assert f"| {row.label} " in text and f"{1e3 * row.flat_length_m:.1f}" in text


def test_a_failed_result_is_refused_naming_the_file_and_reason(unconverged, tmp_path):
    path, ds = unconverged
    with pytest.raises(NotDeployedError, match=rf"{path}.*did not converge \(gave up"):
        write_cut_list(cut_list(ds, path), tmp_path / "out")
    assert not (tmp_path / "out").exists()

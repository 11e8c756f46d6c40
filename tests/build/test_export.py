"""Every export format read back (rhino3dm for .3dm; plain parsers for OBJ, JSON, VTU/PVD)
equals the dataset: node positions, rods as ordered nodes, crossings, ends, utilisation."""

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import rhino3dm

from gridshell.build import FORMATS, JSON_SCHEMA, cut_list, export
from gridshell.reporting.figures import dataset_target, rod_nodes
from gridshell.reporting.result_fields import NotDeployedError


def rhino_objects(path):
    """{layer full path: [(name, user strings, points (k, 3))]} of a .3dm file."""
    model = rhino3dm.File3dm.Read(str(path))
    assert model.Settings.ModelUnitSystem == rhino3dm.UnitSystem.Meters
    layers = {layer.Index: layer.FullPath for layer in model.Layers}
    out = {name: [] for name in layers.values()}
    for obj in model.Objects:
        geometry = obj.Geometry
        if isinstance(geometry, rhino3dm.PolylineCurve):
            pts = [geometry.Point(k) for k in range(geometry.PointCount)]
        else:
            pts = [geometry.Location]
        out[layers[obj.Attributes.LayerIndex]].append(
            (
                obj.Attributes.Name,
                dict(obj.Attributes.GetUserStrings()),
                np.array([[p.X, p.Y, p.Z] for p in pts]),
            )
        )
    return out


def test_3dm_round_trip(hemisphere, tmp_path):
    path, ds = hemisphere
    (written,) = export(ds, path, "3dm", tmp_path / "design.3dm")
    layers = rhino_objects(written)
    root = path.stem
    expected = {root} | {
        f"{root}::{state}{part}"
        for state in ("flat", "deployed")
        for part in ("", "::x rods", "::y rods", "::crossings", "::ends")
    }
    assert set(layers) == expected
    nodes = rod_nodes(ds)
    cut = cut_list(ds, path)
    for state, positions in (("flat", ds.rest_positions.values), ("deployed", ds.positions.values)):
        rods = layers[f"{root}::{state}::x rods"] + layers[f"{root}::{state}::y rods"]
        assert len(rods) == ds.sizes["rod"]
        for name, text, points in rods:
            r = int(text["rod"])
            assert name == text["label"] == str(ds.rod_label.values[r])
            np.testing.assert_allclose(points, positions[nodes[r]], atol=1e-12)
            assert float(text["length_m"]) == pytest.approx(cut.rods.flat_length_m[r], abs=1e-6)
            assert "utilisation not available" in text["max_utilisation"]
        crossings = np.array([p[0] for _, _, p in layers[f"{root}::{state}::crossings"]])
        assert len(crossings) == int(ds.is_crossing.sum())
        np.testing.assert_allclose(
            np.sort(crossings, axis=0), np.sort(positions[ds.is_crossing.values == 1], axis=0)
        )
        ends = {(t["rod"], t["end"]): p[0] for _, t, p in layers[f"{root}::{state}::ends"]}
        source = ds.rod_end_initial if state == "flat" else ds.rod_end_final
        for r in range(ds.sizes["rod"]):
            for k, end in enumerate(("start", "end")):
                np.testing.assert_allclose(ends[(str(r), end)], source.values[r, k], atol=1e-12)


def test_3dm_carries_each_rods_max_utilisation(with_strength, tmp_path):
    path, ds = with_strength
    (written,) = export(ds, path, "3dm", tmp_path / "design.3dm")
    layers = rhino_objects(written)
    rods = [obj for name, objs in layers.items() if name.endswith("rods") for obj in objs]
    util = ds.edge_utilisation.values
    for _, text, _ in rods:
        r = int(text["rod"])
        expected = util[ds.edge_rod.values == r].max()
        assert float(text["max_utilisation"]) == pytest.approx(expected, rel=1e-5)  # 6 digits


def read_obj(path) -> dict:
    """{object: (vertices (k, 3), {group: 0-based vertex indices of its polyline})}."""
    objects, vertices, current = {}, [], None
    for line in path.read_text().splitlines():
        key, *rest = line.split()
        if key == "o":
            current = objects.setdefault(rest[0], ([], {}))
            group = None
        elif key == "v":
            vertices.append([float(v) for v in rest])
            current[0].append(len(vertices) - 1)
        elif key == "g":
            group = rest[0]
        elif key == "l":
            current[1][group] = [int(i) - 1 for i in rest]
    return {
        name: (np.array(vertices)[ids], {g: np.array(v) - ids[0] for g, v in lines.items()})
        for name, (ids, lines) in objects.items()
    }


def test_obj_round_trip(hemisphere, tmp_path):
    path, ds = hemisphere
    (written,) = export(ds, path, "obj", tmp_path / "design.obj")
    objects = read_obj(written)
    assert set(objects) == {"deployed", "flat"}
    nodes = rod_nodes(ds)
    for state, positions in (("flat", ds.rest_positions.values), ("deployed", ds.positions.values)):
        vertices, lines = objects[state]
        np.testing.assert_allclose(vertices, positions, atol=1e-8)
        assert list(lines) == [str(label) for label in ds.rod_label.values]
        for r, label in enumerate(lines):
            np.testing.assert_array_equal(lines[label], nodes[r])


def test_json_round_trip(with_strength, tmp_path):
    path, ds = with_strength
    (written,) = export(ds, path, "json", tmp_path / "design.json")
    doc = json.loads(written.read_text())
    assert doc["schema"] == JSON_SCHEMA and doc["units"]["length"] == "m"
    assert doc["section"] == json.loads(ds.attrs["section"])
    assert doc["design"]["section_description"] == ds.attrs["section_description"]
    nodes = doc["nodes"]
    np.testing.assert_array_equal([n["flat"] for n in nodes], ds.rest_positions.values)
    np.testing.assert_array_equal([n["deployed"] for n in nodes], ds.positions.values)
    np.testing.assert_array_equal([n["crossing"] for n in nodes], ds.is_crossing.values == 1)
    distance = dataset_target(ds).closest_points(ds.positions.values)[1]
    np.testing.assert_allclose([n["distance_to_target_m"] for n in nodes], distance)
    util = ds.edge_utilisation.values
    for rod, expected in zip(doc["rods"], rod_nodes(ds), strict=True):
        assert rod["nodes"] == expected.tolist()
        on_rod = util[ds.edge_rod.values == rod["id"]]
        assert rod["edge_utilisation"] == on_rod.tolist()
        assert rod["max_utilisation"] == on_rod.max()
    edges = ds.edge_nodes.values
    for node in nodes[:20]:
        touching = util[(edges == node["id"]).any(axis=1)]
        assert node["utilisation"] == touching.max()
    for crossing in doc["crossings"]:
        (node,) = crossing["nodes"]
        assert nodes[node]["crossing"]
        assert crossing["deployed"] == nodes[node]["deployed"]
        assert {r for r in ds.node_rod.values[node]} == set(crossing["rods"])
    assert len(doc["crossings"]) == int(ds.is_crossing.sum())
    for end in doc["ends"]:
        k = 0 if end["end"] == "start" else 1
        np.testing.assert_allclose(end["footprint"], ds.rod_end_initial.values[end["rod"], k])
        np.testing.assert_allclose(end["boundary"], ds.positions.values[end["node"]])


def read_vtu(path) -> dict:
    """Points, polylines (node lists), types and the point/cell arrays of a .vtu file."""
    piece = ET.parse(path).getroot().find("UnstructuredGrid/Piece")

    def arrays(section):
        out = {}
        for a in piece.find(section):
            values = np.array(a.text.split(), dtype=float if a.get("type") == "Float64" else int)
            out[a.get("Name")] = values.reshape(-1, int(a.get("NumberOfComponents", 1))).squeeze()
        return out

    cells = arrays("Cells")
    starts = np.concatenate([[0], cells["offsets"][:-1]])
    points = arrays("Points")["Points"]
    assert len(points) == int(piece.get("NumberOfPoints"))
    return {
        "points": points,
        "polylines": [
            cells["connectivity"][a:b] for a, b in zip(starts, cells["offsets"], strict=True)
        ],
        "types": cells["types"],
        "point": arrays("PointData"),
        "cell": arrays("CellData"),
    }


def test_vtu_and_pvd_round_trip(with_strength, tmp_path):
    path, ds = with_strength
    written = export(ds, path, "vtu", tmp_path / "design.vtu")
    assert {p.name for p in written} == {"design.vtu", "design.pvd"} | {
        f"snapshot_{k:03d}.vtu" for k in range(ds.sizes["snapshot"])
    }
    grid = read_vtu(tmp_path / "design.vtu")
    np.testing.assert_allclose(grid["points"], ds.positions.values, rtol=1e-11, atol=1e-12)
    assert (grid["types"] == 4).all()
    for got, expected in zip(grid["polylines"], rod_nodes(ds), strict=True):
        np.testing.assert_array_equal(got, expected)
    distance = dataset_target(ds).closest_points(ds.positions.values)[1]
    np.testing.assert_allclose(grid["point"]["distance_to_target"], distance, atol=1e-12)
    edges, util = ds.edge_nodes.values, ds.edge_utilisation.values
    node_util = [util[(edges == n).any(axis=1)].max() for n in range(ds.sizes["node"])]
    np.testing.assert_allclose(grid["point"]["utilisation"], node_util, rtol=1e-11)
    np.testing.assert_allclose(grid["point"]["flat_position"], ds.rest_positions.values, atol=1e-12)
    np.testing.assert_array_equal(grid["cell"]["family"], [0] * 5 + [1] * 5)

    collection = ET.parse(tmp_path / "design.pvd").getroot().find("Collection")
    steps = [(float(d.get("timestep")), d.get("file")) for d in collection]
    np.testing.assert_allclose([t for t, _ in steps], ds.snapshot_parameter.values)
    for (_, name), positions in zip(steps, ds.snapshot_positions.values, strict=True):
        snapshot = read_vtu(tmp_path / name)
        np.testing.assert_allclose(snapshot["points"], positions, rtol=1e-11, atol=1e-12)
        assert "utilisation" not in snapshot["point"]  # known for the final state only
        distance = dataset_target(ds).closest_points(positions)[1]
        np.testing.assert_allclose(snapshot["point"]["distance_to_target"], distance, atol=1e-12)


def test_a_result_without_snapshots_gets_a_one_step_series(hemisphere, tmp_path):
    """The snapshot folder is there also without snapshots (the pipeline's build step declares
    it): one step, the deployed shell."""
    path, ds = hemisphere
    bare = ds.drop_dims("snapshot")
    written = export(bare, path, "vtu", tmp_path / "design.vtu")
    assert {p.relative_to(tmp_path).as_posix() for p in written} == {
        "design.vtu",
        "design.pvd",
        "design_snapshots/snapshot_000.vtu",
    }
    collection = ET.parse(tmp_path / "design.pvd").getroot().find("Collection")
    assert [(float(d.get("timestep")), d.get("file")) for d in collection] == [
        (0.0, "design_snapshots/snapshot_000.vtu")
    ]
    step = read_vtu(tmp_path / "design_snapshots/snapshot_000.vtu")
    np.testing.assert_allclose(step["points"], ds.positions.values, rtol=1e-11, atol=1e-12)


@pytest.mark.parametrize("fmt", FORMATS)
def test_a_failed_result_is_not_exported(unconverged, tmp_path, fmt):
    path, ds = unconverged
    with pytest.raises(NotDeployedError, match=rf"{path}: the simulation did not converge"):
        export(ds, path, fmt, tmp_path / f"design.{fmt}")
    assert list(tmp_path.iterdir()) == []


def test_an_unknown_format_is_refused(hemisphere):
    path, ds = hemisphere
    with pytest.raises(ValueError, match="unknown export format 'stl'"):
        export(ds, path, "stl")

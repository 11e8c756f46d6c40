"""ParaView export: VTK XML unstructured grids (``.vtu``, ASCII) of polylines and a ``.pvd``
collection of the buckling snapshots, written with the standard library's XML tools.

``NAME.vtu`` holds the deployed shell: one polyline cell (VTK type 4) per rod over the shared
nodes; point data ``distance_to_target`` (m), ``utilisation`` (1, the largest of the node's
edges; only when the dataset has utilisation), ``is_crossing`` and ``flat_position`` (m); cell
data ``rod``, ``family`` (0: x, 1: y), ``flat_length`` (m) and ``max_utilisation``.
``NAME.pvd`` lists ``NAME_snapshots/snapshot_KKK.vtu`` with the actuation parameter (lambda, or
time in s) as timestep; snapshots carry the same arrays except the utilisation, which is known
for the final state only. A dataset without snapshots gives a one-step series of the deployed
shell (``snapshot_000.vtu``, timestep 0), so the snapshot folder always exists.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from gridshell.build.model import BuildModel
from gridshell.io import write_atomically

VTK_POLY_LINE = 4
FAMILY_CODE = {"x": 0, "y": 1}


def _array(parent: ET.Element, name: str, values, components: int = 1) -> None:
    values = np.asarray(values)
    kind = "Float64" if values.dtype.kind == "f" else "Int64"
    if values.dtype == np.uint8:
        kind = "UInt8"
    element = ET.SubElement(parent, "DataArray", type=kind, Name=name, format="ascii")
    if components > 1:
        element.set("NumberOfComponents", str(components))
    fmt = "{:.12g}" if kind == "Float64" else "{:d}"
    element.text = " ".join(fmt.format(v) for v in values.ravel().tolist())


def vtu_tree(m: BuildModel, positions: np.ndarray, distance: np.ndarray, final: bool):
    """The VTK XML tree of the rods at node ``positions`` (m), see the module docstring."""
    root = ET.Element("VTKFile", type="UnstructuredGrid", version="1.0", byte_order="LittleEndian")
    piece = ET.SubElement(
        ET.SubElement(root, "UnstructuredGrid"),
        "Piece",
        NumberOfPoints=str(len(positions)),
        NumberOfCells=str(len(m.rods)),
    )
    points = ET.SubElement(piece, "PointData", Scalars="distance_to_target")
    _array(points, "distance_to_target", distance)
    if final and m.node_utilisation is not None:
        _array(points, "utilisation", m.node_utilisation)
    _array(points, "is_crossing", m.is_crossing.astype(np.uint8))
    _array(points, "flat_position", m.flat, 3)
    cells = ET.SubElement(piece, "CellData", Scalars="rod")
    _array(cells, "rod", np.arange(len(m.rods)))
    _array(cells, "family", np.array([FAMILY_CODE[f] for f in m.families]))
    _array(cells, "flat_length", m.rod_lengths)
    if m.rod_utilisation is not None:
        _array(cells, "max_utilisation", m.rod_utilisation)
    _array(ET.SubElement(piece, "Points"), "Points", positions, 3)
    topology = ET.SubElement(piece, "Cells")
    _array(topology, "connectivity", np.concatenate(m.rods))
    _array(topology, "offsets", np.cumsum([len(nodes) for nodes in m.rods]))
    _array(topology, "types", np.full(len(m.rods), VTK_POLY_LINE, dtype=np.uint8))
    return ET.ElementTree(root)


def pvd_tree(steps: list[tuple[float, str]]) -> ET.ElementTree:
    """A ParaView collection of (timestep, relative file name)."""
    root = ET.Element("VTKFile", type="Collection", version="0.1")
    collection = ET.SubElement(root, "Collection")
    for time, name in steps:
        ET.SubElement(collection, "DataSet", timestep=f"{time:.12g}", part="0", file=name)
    return ET.ElementTree(root)


def _writer(tree: ET.ElementTree):
    ET.indent(tree)
    return lambda tmp: tree.write(tmp, encoding="utf-8", xml_declaration=True)


def write_vtu(m: BuildModel, path) -> list[Path]:
    """Write ``path`` (``NAME.vtu``), ``NAME.pvd`` and the snapshot files beside it."""
    path = Path(path)
    folder = f"{path.stem}_snapshots"
    writers = {path: _writer(vtu_tree(m, m.deployed, m.node_distance, final=True))}
    series = list(zip(m.snapshots, m.snapshot_distance, strict=True))
    steps = []
    for k, ((value, positions), distance) in enumerate(
        series or [((0.0, m.deployed), m.node_distance)]
    ):
        name = f"{folder}/snapshot_{k:03d}.vtu"
        writers[path.parent / name] = _writer(vtu_tree(m, positions, distance, final=False))
        steps.append((value, name))
    writers[path.with_suffix(".pvd")] = _writer(pvd_tree(steps))
    return write_atomically(writers)

"""Rhino ``.3dm`` export (rhino3dm, model units metres).

Layers: one root layer named after the design (its user text: title, source, status,
utilisation, section and material), with ``flat`` and ``deployed`` below it, and below each of
those ``x rods``, ``y rods`` (one polyline per rod), ``crossings`` and ``ends`` (points). Every
rod carries the user text ``rod``, ``label``, ``family``, ``length_m`` (flat length) and
``max_utilisation`` (or why there is none); crossings carry ``crossing``, ``rods`` and
``stations_m``; ends carry ``rod``, ``end`` (start or end) and ``boundary_m``.
"""

from __future__ import annotations

import json
from pathlib import Path

import rhino3dm

from gridshell.build.model import BuildModel
from gridshell.io import write_atomically

RHINO_VERSION = 8
STATES = ("flat", "deployed")
FAMILY_LAYERS = {"x": "x rods", "y": "y rods"}


def _layer(model: rhino3dm.File3dm, name: str, parent=None, user: dict | None = None) -> int:
    layer = rhino3dm.Layer()
    layer.Name = name
    if parent is not None:
        layer.ParentLayerId = model.Layers[parent].Id
    for key, value in (user or {}).items():
        layer.SetUserString(key, value)
    return model.Layers.Add(layer)


def _attributes(layer: int, name: str, user: dict) -> rhino3dm.ObjectAttributes:
    attributes = rhino3dm.ObjectAttributes()
    attributes.LayerIndex = layer
    attributes.Name = name
    for key, value in user.items():
        attributes.SetUserString(key, str(value))
    return attributes


def _point(xyz) -> rhino3dm.Point3d:
    return rhino3dm.Point3d(*(float(v) for v in xyz))


def _rod_text(m: BuildModel, r: int) -> dict:
    utilisation = m.utilisation_note if m.rod_utilisation is None else f"{m.rod_utilisation[r]:.6g}"
    return {
        "rod": r,
        "label": m.labels[r],
        "family": m.families[r],
        "length_m": f"{m.rod_lengths[r]:.6f}",
        "max_utilisation": utilisation,
    }


def _add_state(doc: rhino3dm.File3dm, m: BuildModel, state: str, parent: int) -> None:
    positions = m.flat if state == "flat" else m.deployed
    root = _layer(doc, state, parent)
    family_layer = {f: _layer(doc, name, root) for f, name in FAMILY_LAYERS.items()}
    for r, nodes in enumerate(m.rods):
        line = rhino3dm.Polyline(len(nodes))
        for p in positions[nodes]:
            line.Add(*(float(v) for v in p))
        doc.Objects.AddPolyline(
            line, _attributes(family_layer[m.families[r]], m.labels[r], _rod_text(m, r))
        )
    crossings = _layer(doc, "crossings", root)
    for c in m.cut.crossings.itertuples():
        xyz = positions[c.node_a]
        text = {
            "crossing": c.crossing,
            "rods": f"{c.label_a} {c.label_b}",
            "stations_m": f"{c.station_a_m:.6f} {c.station_b_m:.6f}",
        }
        doc.Objects.AddPoint(_point(xyz), _attributes(crossings, f"c{c.crossing}", text))
    ends = _layer(doc, "ends", root)
    for row in m.cut.rods.itertuples():
        for end in ("start", "end"):
            footprint = [getattr(row, f"{end}_footprint_{c}_m") for c in "xy"] + [0.0]
            boundary = [getattr(row, f"{end}_boundary_{c}_m") for c in "xyz"]
            text = {
                "rod": row.rod,
                "end": end,
                "boundary_m": " ".join(f"{v:.6f}" for v in boundary),
            }
            xyz = footprint if state == "flat" else boundary
            doc.Objects.AddPoint(_point(xyz), _attributes(ends, f"{row.label} {end}", text))


def write_3dm(m: BuildModel, path) -> list[Path]:
    """Write the design as a Rhino 8 ``.3dm`` file at ``path``."""
    doc = rhino3dm.File3dm()
    doc.Settings.ModelUnitSystem = rhino3dm.UnitSystem.Meters
    meta = {
        "title": m.meta["title"],
        "source": m.source,
        "status": f"converged; stable: {m.meta['stable']}; check: {m.meta['check']}",
        "utilisation": m.utilisation_note,
        "section": m.meta["section_description"],
        "section_json": json.dumps(m.meta["section"]),
    }
    root = _layer(doc, m.name, None, meta)
    for state in STATES:
        _add_state(doc, m, state, root)

    def write(tmp: Path) -> None:
        if not doc.Write(str(tmp), RHINO_VERSION):
            raise OSError(f"rhino3dm could not write {path}")

    return write_atomically({Path(path): write})

"""Plain-text exports: OBJ polylines and a JSON document (schema ``gridshell-build/1``,
described in docs/build.md). Lengths in m."""

from __future__ import annotations

import json
from pathlib import Path

from gridshell.build.model import BuildModel
from gridshell.io import write_atomically

JSON_SCHEMA = "gridshell-build/1"


def _optional(values, index):
    return None if values is None else float(values[index])


def obj_text(m: BuildModel) -> str:
    """OBJ with two objects, ``deployed`` and ``flat``: their nodes as ``v`` lines and one
    ``g <rod label>`` group with one ``l`` line (1-based vertex indices) per rod."""
    lines = [
        f"# gridshell: {m.meta['title']}",
        f"# source: {m.source}",
        "# units: m; objects: deployed, flat; one group and polyline per rod",
        f"# {m.utilisation_note}",
    ]
    for k, (state, positions) in enumerate((("deployed", m.deployed), ("flat", m.flat))):
        first = 1 + k * len(positions)
        lines.append(f"o {state}")
        lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in positions]
        for label, nodes in zip(m.labels, m.rods, strict=True):
            lines += [f"g {label}", "l " + " ".join(str(first + int(n)) for n in nodes)]
    return "\n".join(lines) + "\n"


def json_document(m: BuildModel) -> dict:
    """The JSON export as a dict of JSON types (see docs/build.md for the schema)."""
    utilisation = m.edge_utilisation
    return {
        "schema": JSON_SCHEMA,
        "units": {"length": "m", "utilisation": "1"},
        "source": m.source,
        "design": {k: v for k, v in m.meta.items() if k != "section"},
        "section": m.meta["section"],
        "utilisation": {"available": utilisation is not None, "note": m.utilisation_note},
        "nodes": [
            {
                "id": i,
                "flat": m.flat[i].tolist(),
                "deployed": m.deployed[i].tolist(),
                "crossing": bool(m.is_crossing[i]),
                "fixed": bool(m.is_fixed[i]),
                "distance_to_target_m": float(m.node_distance[i]),
                "utilisation": _optional(m.node_utilisation, i),
            }
            for i in range(len(m.flat))
        ],
        "rods": [
            {
                "id": r,
                "label": m.labels[r],
                "family": m.families[r],
                "nodes": [int(n) for n in nodes],
                "flat_length_m": float(m.rod_lengths[r]),
                "max_utilisation": _optional(m.rod_utilisation, r),
                "edge_utilisation": None
                if utilisation is None
                else utilisation[m.edge_rod == r].tolist(),
            }
            for r, nodes in enumerate(m.rods)
        ],
        "crossings": [
            {
                "id": int(c.crossing),
                "nodes": sorted({int(c.node_a), int(c.node_b)}),
                "rods": [int(c.rod_a), int(c.rod_b)],
                "stations_m": [float(c.station_a_m), float(c.station_b_m)],
                "deployed": [float(c.x_m), float(c.y_m), float(c.z_m)],
            }
            for c in m.cut.crossings.itertuples()
        ],
        "ends": [
            {
                "rod": int(row.rod),
                "end": end,
                "node": int(m.rods[row.rod][0 if end == "start" else -1]),
                "footprint": [getattr(row, f"{end}_footprint_{c}_m") for c in "xy"] + [0.0],
                "boundary": [getattr(row, f"{end}_boundary_{c}_m") for c in "xyz"],
            }
            for row in m.cut.rods.itertuples()
            for end in ("start", "end")
        ],
    }


def write_obj(m: BuildModel, path) -> list[Path]:
    """Write the OBJ export at ``path``."""
    text = obj_text(m)
    return write_atomically({Path(path): lambda tmp: tmp.write_text(text, encoding="utf-8")})


def write_json(m: BuildModel, path) -> list[Path]:
    """Write the JSON export at ``path``."""
    text = json.dumps(json_document(m), indent=1)
    return write_atomically({Path(path): lambda tmp: tmp.write_text(text, encoding="utf-8")})

"""The cut list of a design: what a builder needs to cut, mark and lay out the flat grid.

Per rod: its flat length, the stations of its crossings measured along the flat rod from its
start end (the end at the negative x or y of the footprint), its two ends in the footprint and
on the final boundary, section and material (in words). Per crossing: its two rods (the x-family rod
first), both stations, its deployed position and its node(s) in the dataset. Every number
comes from the result dataset; lengths in m in the CSV files, in mm in the Markdown.

A rod end that the simulation merged into a nearby crossing (see
:mod:`gridshell.mechanics.network`) keeps its true footprint position here: the rod is cut to
its full length, and that crossing sits a few millimetres from its end.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from gridshell.io import write_atomically
from gridshell.reporting.result_fields import (
    check_deployed,
    rod_families,
    rod_max_utilisation,
    section_text,
    utilisation_note,
)

CUT_LIST_FILES = ("cutlist_rods.csv", "cutlist_crossings.csv", "cutlist.md")
#: Crossing nodes closer than this in the flat grid are one crossing (two-node spring joints).
SAME_POINT = 1e-9


@dataclass(frozen=True)
class CutList:
    """The rod and crossing tables of one design, with its title and status lines."""

    rods: pd.DataFrame
    crossings: pd.DataFrame
    title: str
    notes: tuple[str, ...]

    def markdown(self) -> str:
        """Both tables in mm under the title and status lines (coordinates as tuples)."""

        def mm(*values) -> str:
            return ", ".join(f"{1e3 * float(v):.1f}" for v in values)

        rods = pd.DataFrame(
            {
                "rod": self.rods.rod,
                "label": self.rods.label,
                "length (mm)": [mm(v) for v in self.rods.flat_length_m],
                "crossing stations from start (mm)": [
                    mm(*text.split(";")) if text else "" for text in self.rods.crossing_stations
                ],
                **{
                    f"{end} in footprint (mm)": [
                        mm(*xy) for xy in self.rods[[f"{end}_footprint_{c}_m" for c in "xy"]].values
                    ]
                    for end in ("start", "end")
                },
                **{
                    f"{end} on boundary (mm)": [
                        mm(*p) for p in self.rods[[f"{end}_boundary_{c}_m" for c in "xyz"]].values
                    ]
                    for end in ("start", "end")
                },
            }
        )
        if "max_utilisation" in self.rods:
            rods["max utilisation"] = [f"{v:.3g}" for v in self.rods.max_utilisation]
        crossings = pd.DataFrame(
            {
                "crossing": self.crossings.crossing,
                "rods": self.crossings.label_a + " / " + self.crossings.label_b,
                "stations (mm)": [
                    mm(a, b) for a, b in self.crossings[["station_a_m", "station_b_m"]].values
                ],
                "deployed x, y, z (mm)": [
                    mm(*p) for p in self.crossings[["x_m", "y_m", "z_m"]].values
                ],
            }
        )
        lines = [f"# Cut list: {self.title}", "", *[f"- {note}" for note in self.notes], ""]
        lines += ["## Rods", "", rods.to_markdown(index=False), ""]
        lines += ["## Crossings", "", crossings.to_markdown(index=False), ""]
        return "\n".join(lines)


def _crossing_groups(ds: xr.Dataset) -> list[list[tuple[int, int]]]:
    """(rod, node) pairs of every crossing: one shared node or two coincident nodes."""
    rest = ds.rest_positions.values
    node_rod = ds.node_rod.values
    groups: dict[tuple, list[tuple[int, int]]] = {}
    for node in np.flatnonzero(ds.is_crossing.values):
        key = tuple(np.round(rest[node] / SAME_POINT).astype(np.int64))
        groups.setdefault(key, []).extend((int(r), int(node)) for r in node_rod[node] if r >= 0)
    bad = [g for g in groups.values() if len({r for r, _ in g}) != 2]
    if bad:
        raise ValueError(f"crossings must join exactly two rods; these do not: {bad[:3]}")
    return [sorted(g) for g in groups.values()]


def cut_list(ds: xr.Dataset, source="dataset") -> CutList:
    """The cut list of the deployed design in ``ds`` (``source`` names it in messages).

    Raises :class:`~gridshell.reporting.result_fields.NotDeployedError` for a failed or
    unconverged result.
    """
    check_deployed(ds, source)
    rest, deployed = ds.rest_positions.values, ds.positions.values
    starts, ends = ds.rod_end_initial.values[:, 0], ds.rod_end_initial.values[:, 1]
    lengths = np.linalg.norm(ends - starts, axis=1)
    units = (ends - starts) / lengths[:, None]
    labels = [str(label) for label in ds.rod_label.values]
    families = rod_families(ds)

    def station(rod: int, node: int) -> float:
        return float((rest[node] - starts[rod]) @ units[rod])

    rows = []
    for group in _crossing_groups(ds):
        (rod_a, node_a), (rod_b, node_b) = group[0], group[-1]
        rows.append(
            {
                "rod_a": rod_a,
                "label_a": labels[rod_a],
                "station_a_m": station(rod_a, node_a),
                "rod_b": rod_b,
                "label_b": labels[rod_b],
                "station_b_m": station(rod_b, node_b),
                "node_a": node_a,
                "node_b": node_b,
                **dict(zip(("x_m", "y_m", "z_m"), deployed[node_a], strict=True)),
            }
        )
    crossings = pd.DataFrame(rows).sort_values(["rod_a", "station_a_m"], ignore_index=True)
    crossings.insert(0, "crossing", np.arange(len(crossings)))

    stations: dict[int, list[tuple[float, int]]] = {}
    for row in crossings.itertuples():
        stations.setdefault(row.rod_a, []).append((row.station_a_m, row.crossing))
        stations.setdefault(row.rod_b, []).append((row.station_b_m, row.crossing))
    finals = ds.rod_end_final.values
    max_util = rod_max_utilisation(ds)
    rod_rows = []
    for r in range(len(labels)):
        on_rod = sorted(stations.get(r, []))
        row = {
            "rod": r,
            "label": labels[r],
            "family": families[r],
            "flat_length_m": lengths[r],
            "n_crossings": len(on_rod),
            "crossing_ids": ";".join(str(c) for _, c in on_rod),
            "crossing_stations": ";".join(f"{s:.6f}" for s, _ in on_rod),
        }
        for end, name in ((0, "start"), (1, "end")):
            footprint = ds.rod_end_initial.values[r, end]
            row |= {f"{name}_footprint_{c}_m": footprint[i] for i, c in enumerate("xy")}
            row |= {f"{name}_boundary_{c}_m": finals[r, end, i] for i, c in enumerate("xyz")}
        row["section"] = section_text(ds)
        if max_util is not None:
            row["max_utilisation"] = max_util[r]
        rod_rows.append(row)
    notes = (
        f"source: {source}",
        f"status: converged; stable: {'yes' if int(ds.stable) else 'no'}; "
        f"check: {ds.attrs.get('fitness_check', 'not recorded')}",
        utilisation_note(ds),
        f"section and material: {section_text(ds)}",
        "stations: distance along the flat rod from its start end (the footprint end at "
        "negative x for x rods, negative y for y rods)",
    )
    return CutList(pd.DataFrame(rod_rows), crossings, ds.attrs["title"], notes)


def write_cut_list(cut: CutList, folder) -> list[Path]:
    """Write ``cutlist_rods.csv``, ``cutlist_crossings.csv`` (m) and ``cutlist.md`` (mm) into
    ``folder`` (created if missing), all or none."""
    folder = Path(folder)
    texts = {
        folder / CUT_LIST_FILES[0]: cut.rods.to_csv(index=False, float_format="%.6f"),
        folder / CUT_LIST_FILES[1]: cut.crossings.to_csv(index=False, float_format="%.6f"),
        folder / CUT_LIST_FILES[2]: cut.markdown(),
    }
    return write_atomically(
        {
            path: (lambda tmp, text=text: tmp.write_text(text, encoding="utf-8"))
            for path, text in texts.items()
        }
    )

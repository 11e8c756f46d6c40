"""What every export holds, gathered once from a result dataset: rods as ordered node lists,
flat and deployed positions, the cut list, utilisation (when the dataset has it), the distance
of every node to the target and the buckling snapshots. Lengths in m.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from gridshell.build.cutlist import CutList, cut_list
from gridshell.reporting.figures import rod_nodes
from gridshell.reporting.result_fields import (
    edge_utilisation,
    node_distance,
    node_max,
    rod_families,
    rod_max_utilisation,
    section_mapping,
    section_text,
    utilisation_note,
)


@dataclass(frozen=True)
class BuildModel:
    """One deployed design, ready to export.

    ``rods[r]`` are the node indices of rod r from its start end (its edges, in the same
    order, are those with ``edge_rod == r``); ``node_utilisation`` is the
    largest utilisation of a node's edges and ``rod_utilisation`` that of a rod's edges (both
    None when the dataset has no utilisation); ``snapshots`` pairs each recorded actuation
    parameter (``snapshot_units``: "1" for lambda, "s" for time) with the node positions, and
    ``snapshot_distance`` holds their nodes' distances to the target.
    """

    name: str
    source: str
    flat: np.ndarray
    deployed: np.ndarray
    rods: tuple[np.ndarray, ...]
    labels: tuple[str, ...]
    families: tuple[str, ...]
    is_crossing: np.ndarray
    is_fixed: np.ndarray
    edge_rod: np.ndarray
    cut: CutList
    node_distance: np.ndarray
    edge_utilisation: np.ndarray | None
    node_utilisation: np.ndarray | None
    rod_utilisation: np.ndarray | None
    utilisation_note: str
    snapshots: tuple[tuple[float, np.ndarray], ...]
    snapshot_distance: tuple[np.ndarray, ...]
    snapshot_units: str
    meta: dict

    @property
    def rod_lengths(self) -> np.ndarray:
        """Flat (cut) length of every rod, m."""
        return self.cut.rods.flat_length_m.to_numpy()


def _meta(ds: xr.Dataset) -> dict:
    """Design identity and status for the file headers (JSON types only)."""
    a = ds.attrs
    out = {
        "title": a["title"],
        "target": a["target_name"],
        "rods": 2 * int(a["rods_per_direction"]),
        "boundary_semi_axes_m": json.loads(a["boundary_semi_axes"]),
        "converged": bool(int(ds.converged)),
        "stable": bool(int(ds.stable)),
        "check": a.get("fitness_check", "not recorded"),
        "gridshell_version": a["gridshell_version"],
        "section": section_mapping(ds),
        "section_description": section_text(ds),
    }
    for name in ("fitness", "mean_distance", "max_distance", "max_abs_strain"):
        if name in ds:
            out[name] = float(ds[name])
    return out


def build_model(ds: xr.Dataset, source) -> BuildModel:
    """The export model of ``ds`` read from file ``source``; raises
    :class:`~gridshell.reporting.result_fields.NotDeployedError` for a failed result."""
    cut = cut_list(ds, source)  # refuses failed or unconverged results first
    utilisation = edge_utilisation(ds)
    snapshots = ()
    units = "1"
    if "snapshot_positions" in ds:
        snapshots = tuple(
            (float(v), p)
            for v, p in zip(ds.snapshot_parameter.values, ds.snapshot_positions.values, strict=True)
        )
        units = ds.snapshot_parameter.attrs["units"]
    return BuildModel(
        name=Path(str(source)).stem,
        source=str(source),
        flat=ds.rest_positions.values,
        deployed=ds.positions.values,
        rods=tuple(rod_nodes(ds)),
        labels=tuple(str(label) for label in ds.rod_label.values),
        families=tuple(rod_families(ds)),
        is_crossing=ds.is_crossing.values.astype(bool),
        is_fixed=ds.is_fixed.values.astype(bool),
        edge_rod=ds.edge_rod.values,
        cut=cut,
        node_distance=node_distance(ds),
        edge_utilisation=utilisation,
        node_utilisation=None if utilisation is None else node_max(ds, utilisation),
        rod_utilisation=rod_max_utilisation(ds),
        utilisation_note=utilisation_note(ds),
        snapshots=snapshots,
        snapshot_distance=tuple(node_distance(ds, p) for _, p in snapshots),
        snapshot_units=units,
        meta=_meta(ds),
    )

"""Fields of a simulation dataset that the viewer and the build files show: whether the result
can be built from, rod families, utilisation (when the dataset holds it) and the distance of
every node to the target.

Utilisation (combined stress over design strength, 1) is read from the dataset's per-edge
``edge_utilisation`` variable; it is never estimated here. A dataset without it is reported as
such (:func:`utilisation_note`), and callers colour by the distance to the target instead.
Lengths in m.
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from gridshell.reporting.figures import dataset_target

UTILISATION = "edge_utilisation"
FAMILIES = ("x", "y")


class NotDeployedError(ValueError):
    """The dataset holds no deployed shape to build from (failed or unconverged solve)."""


def check_deployed(ds: xr.Dataset, source) -> None:
    """Raise :class:`NotDeployedError` naming ``source`` (the dataset's file) and the reason
    unless ``ds`` is a simulation result that converged to finite node positions."""
    missing = [name for name in ("converged", "positions", "edge_nodes") if name not in ds]
    if missing:
        raise NotDeployedError(
            f"{source}: not a simulation result dataset (no variable {', '.join(missing)}); "
            "nothing written"
        )
    if not int(ds.converged):
        reason = ds.attrs.get("reason", "no reason recorded")
        raise NotDeployedError(
            f"{source}: the simulation did not converge ({reason}); nothing written"
        )
    if not np.isfinite(ds.positions.values).all():
        raise NotDeployedError(f"{source}: node positions are not finite; nothing written")


def rod_families(ds: xr.Dataset) -> list[str]:
    """Family of every rod: "x" (parallel to x in the flat grid) or "y", from its label."""
    labels = [str(label) for label in ds.rod_label.values]
    bad = [label for label in labels if label[:1] not in FAMILIES]
    if bad:
        raise ValueError(f"rod labels {bad} do not start with a family letter x or y")
    return [label[0] for label in labels]


def edge_utilisation(ds: xr.Dataset) -> np.ndarray | None:
    """Per-edge utilisation (1) from the dataset, None when the dataset has none."""
    return ds[UTILISATION].values.astype(float) if UTILISATION in ds else None


def rod_max_utilisation(ds: xr.Dataset) -> np.ndarray | None:
    """Largest edge utilisation of every rod (1), None when the dataset has none."""
    values = edge_utilisation(ds)
    if values is None:
        return None
    out = np.full(ds.sizes["rod"], -np.inf)
    np.maximum.at(out, ds.edge_rod.values, values)
    return out


def node_max(ds: xr.Dataset, edge_values: np.ndarray) -> np.ndarray:
    """Per-node value: the largest of the node's edges (a crossing takes both rods' edges)."""
    out = np.full(ds.sizes["node"], -np.inf)
    edges = ds.edge_nodes.values
    np.maximum.at(out, edges[:, 0], edge_values)
    np.maximum.at(out, edges[:, 1], edge_values)
    return out


def utilisation_note(ds: xr.Dataset) -> str:
    """One line on the utilisation: its maximum, or that the dataset does not hold it."""
    values = edge_utilisation(ds)
    if values is None:
        return f"utilisation not available: the dataset has no {UTILISATION} variable"
    return f"max utilisation {values.max():.3g} (combined stress / design strength)"


def node_distance(ds: xr.Dataset, positions: np.ndarray | None = None) -> np.ndarray:
    """Distance (m) of every node (default: deployed positions) to the dataset's target."""
    points = ds.positions.values if positions is None else np.asarray(positions, dtype=float)
    return dataset_target(ds).closest_points(points)[1]


def section_mapping(ds: xr.Dataset) -> dict:
    """Section and material of the rods (shape, dimensions in m, moduli and strengths in Pa):
    the dataset's ``section`` attribute (JSON), else the ``section`` of its settings."""
    if "section" in ds.attrs:
        return json.loads(ds.attrs["section"])
    return json.loads(ds.attrs["settings"])["section"]


def section_text(ds: xr.Dataset) -> str:
    """The rods' section and material in words: the dataset's ``section_description``
    attribute when it has one, else its section mapping as ``key=value`` text."""
    if "section_description" in ds.attrs:
        return str(ds.attrs["section_description"])
    return ", ".join(
        f"{key}={value:.4g}" if isinstance(value, float) else f"{key}={value}"
        for key, value in section_mapping(ds).items()
        if value is not None
    )

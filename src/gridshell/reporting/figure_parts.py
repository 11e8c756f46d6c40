"""Parts the figures of :mod:`gridshell.reporting.figures` share: rods coloured by their
utilisation, a panel that says a simulation did not converge, 3D axes with readable z ticks,
and labels of buckling snapshots."""

from __future__ import annotations

import textwrap

import numpy as np
import xarray as xr
from matplotlib import colormaps
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.ticker import MaxNLocator
from mpl_toolkits.mplot3d.art3d import Line3DCollection

UTILISATION_MAP = "plasma"
MIN_Z_FRACTION = 0.15
"""Smallest height of a 3D box as a fraction of its width, so a flat grid keeps readable z
ticks."""


def converged(ds: xr.Dataset) -> bool:
    return bool(int(ds.converged)) if "converged" in ds else True


def failure_text(ds: xr.Dataset, width: int = 40) -> str:
    """ "did not converge: <reason>", wrapped to ``width`` characters."""
    return textwrap.fill(f"did not converge: {ds.attrs.get('reason', 'unknown')}", width)


def failed_panel(ax, ds: xr.Dataset, fontsize: int = 9) -> None:
    """An empty panel (2D or 3D axes) that says the simulation did not converge, and why."""
    ax.set_axis_off()
    write = ax.text2D if hasattr(ax, "text2D") else ax.text
    style = {"ha": "center", "va": "center", "color": "tab:red", "fontsize": fontsize}
    write(0.5, 0.5, failure_text(ds), transform=ax.transAxes, **style)


def utilisation_norm(ds: xr.Dataset) -> Normalize | None:
    """Colour scale 0 .. max(1, largest utilisation); None without utilisation."""
    if "edge_utilisation" not in ds:
        return None
    return Normalize(0.0, max(1.0, float(ds.edge_utilisation.max())))


def draw_rods(ax, ds: xr.Dataset, positions: np.ndarray, color: str, rods, coloured: bool) -> None:
    """The rods at ``positions`` (``rods``: their node lists): with ``coloured`` (positions
    being the dataset's equilibrium) edge by edge by their utilisation where the dataset has
    it, else in ``color``."""
    norm = utilisation_norm(ds)
    if norm is None or not coloured:
        for nodes in rods:
            p = positions[nodes]
            ax.plot(p[:, 0], p[:, 1], p[:, 2], color=color, lw=1.2)
        return
    segments = positions[ds.edge_nodes.values]
    cmap = colormaps[UTILISATION_MAP]
    ax.add_collection3d(
        Line3DCollection(segments, colors=cmap(norm(ds.edge_utilisation.values)), lw=1.6)
    )


def utilisation_bar(fig, ax, ds: xr.Dataset) -> None:
    """Colour bar of the utilisation (when the dataset has it), with the limit 1 marked."""
    norm = utilisation_norm(ds)
    if norm is None:
        return
    bar = fig.colorbar(
        ScalarMappable(norm, colormaps[UTILISATION_MAP]), ax=ax, shrink=0.6, pad=0.16
    )
    bar.set_label("utilisation (1: design strength)")
    bar.ax.axhline(1.0, color="k", lw=1.0)


def box_3d(ax, points: np.ndarray, z_range: tuple[float, float] | None = None) -> None:
    """Equal-aspect 3D box around ``points`` (m), at least MIN_Z_FRACTION of its width high,
    with at most four z ticks; ``z_range`` fixes the height range (shared by several panels)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    if z_range is not None:
        lo[2], hi[2] = z_range
    width = max(hi[0] - lo[0], hi[1] - lo[1], 1e-3)
    if hi[2] - lo[2] < MIN_Z_FRACTION * width:
        hi[2] = lo[2] + MIN_Z_FRACTION * width
    ax.set_zlim(lo[2], hi[2])
    ax.zaxis.set_major_locator(MaxNLocator(nbins=3))
    ax.set_box_aspect(hi - lo)


def snapshot_groups(ds: xr.Dataset) -> list[tuple[np.ndarray, str]]:
    """(positions, label) of each distinct recorded stage, labelled with the stored values in
    full precision. Snapshots that hold the same state (requested values passed by one
    continuation step) share one panel whose label names all of them; a value recorded more
    than once (several states, e.g. a coarse solve and a restart) is one panel showing the last
    state, and its label says so."""
    unit = ds.snapshot_parameter.attrs["units"]
    name, suffix = ("lambda", "") if unit == "1" else ("t", " s")
    groups: list[list] = []  # [positions, values, states recorded at the last value]
    for value, positions in zip(
        ds.snapshot_parameter.values, ds.snapshot_positions.values, strict=True
    ):
        value = float(value)
        if groups and np.array_equal(groups[-1][0], positions):
            if value != groups[-1][1][-1]:
                groups[-1][1].append(value)
        elif groups and value == groups[-1][1][-1]:
            groups[-1][0], groups[-1][2] = positions, groups[-1][2] + 1
        else:
            groups.append([positions, [value], 1])
    out = []
    for positions, values, states in groups:
        text = f"{name} = {', '.join(f'{v:.10g}' for v in values)}{suffix}"
        if len(values) > 1:
            text += " (one step)"
        if states > 1:
            text += f" ({states} states recorded, last shown)"
        out.append((positions, text))
    return out

"""Interactive 3D viewer of one design: a self-contained HTML page (plotly, its JavaScript
embedded, so it works offline).

Left: the deployed shell over the translucent target surface, its rods coloured by utilisation
(the largest of each node's edges; red above 1) when the dataset holds it, otherwise by the
distance to the target, and the colour bar says which; a slider steps through the recorded
buckling snapshots (drawn in one colour, since utilisation is known for the final state only).
Right: the flat footprint with the final boundary. A result that did not converge shows the
footprint and the target only, with the reason in the title. Lengths in m.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import plotly.colors as pcolors
import plotly.graph_objects as go
import xarray as xr
from plotly.subplots import make_subplots

from gridshell.io import write_atomically
from gridshell.reporting.figures import dataset_target, rod_nodes
from gridshell.reporting.result_fields import (
    edge_utilisation,
    node_distance,
    node_max,
    utilisation_note,
)

ROD_COLOUR = "#1f77b4"
TARGET_COLOUR = "#ff7f0e"
SNAPSHOT_COLOUR = "#555555"
OVER_LIMIT = ("#d62728", "#67000d")  # utilisation just above 1, and the largest


def _polylines(ds: xr.Dataset, positions: np.ndarray, values=None):
    """x, y, z (and per-point values) of every rod, rods separated by gaps (None)."""
    xyz, colour = [], []
    for nodes in rod_nodes(ds):
        xyz += [*positions[nodes].tolist(), [None, None, None]]
        if values is not None:
            colour += [*values[nodes].tolist(), float(values[nodes[-1]])]  # gap: not drawn
    x, y, z = (list(c) for c in zip(*xyz, strict=True))
    return x, y, z, colour


def _target_surface(ds: xr.Dataset, k: int = 40) -> go.Surface:
    """The target over its boundary ellipse, on a polar grid, translucent."""
    target = dataset_target(ds)
    radius, angle = np.meshgrid(np.linspace(0.0, 1.0, k), np.linspace(0.0, 2 * np.pi, 2 * k))
    x, y = target.a * radius * np.cos(angle), target.b * radius * np.sin(angle)
    return go.Surface(
        x=x,
        y=y,
        z=np.asarray(target.height(x, y), dtype=float),
        opacity=0.3,
        colorscale=[[0, TARGET_COLOUR], [1, TARGET_COLOUR]],
        showscale=False,
        name="target",
        showlegend=True,
        hoverinfo="skip",
    )


def _utilisation_scale(top: float) -> list:
    """Viridis from 0 to 1, red above 1 (over the limit), for a colour range [0, top]."""
    edge = 1.0 / top
    stops = [[edge * k / 10, c] for k, c in enumerate(pcolors.sample_colorscale("Viridis", 11))]
    return stops if top == 1.0 else [*stops, [edge, OVER_LIMIT[0]], [1.0, OVER_LIMIT[1]]]


def _shell_trace(ds: xr.Dataset) -> go.Scatter3d:
    """The deployed rods coloured by utilisation (red above 1), else by distance to target."""
    utilisation = edge_utilisation(ds)
    if utilisation is None:
        values = 1e3 * node_distance(ds)
        title = "distance to<br>target (mm)<br>(no utilisation<br>in dataset)"
        scale = {"colorscale": "Viridis"}
    else:
        values, top = node_max(ds, utilisation), max(1.0, float(utilisation.max()))
        title = "utilisation<br>σ / f<br>(red: over 1)"
        scale = {"colorscale": _utilisation_scale(top), "cmin": 0.0, "cmax": top}
    x, y, z, colour = _polylines(ds, ds.positions.values, values)
    line = {"width": 6, "color": colour, "showscale": True, **scale}
    line["colorbar"] = {"title": {"text": title}, "x": 0.5, "len": 0.8}
    return go.Scatter3d(x=x, y=y, z=z, mode="lines", line=line, name="deployed shell")


def _snapshot_traces(ds: xr.Dataset) -> list[tuple[str, go.Scatter3d]]:
    if "snapshot_positions" not in ds:
        return []
    name = "lambda" if ds.snapshot_parameter.attrs["units"] == "1" else "t (s)"
    out = []
    for value, positions in zip(
        ds.snapshot_parameter.values, ds.snapshot_positions.values, strict=True
    ):
        x, y, z, _ = _polylines(ds, positions)
        label = f"{name} = {value:g}"
        out.append(
            (
                label,
                go.Scatter3d(
                    x=x,
                    y=y,
                    z=z,
                    mode="lines",
                    line={"width": 4, "color": SNAPSHOT_COLOUR},
                    name=label,
                    visible=False,
                    showlegend=False,
                ),
            )
        )
    return out


def _footprint_traces(ds: xr.Dataset) -> list[go.Scatter]:
    x, y, _, _ = _polylines(ds, ds.rest_positions.values)
    a, b = json.loads(ds.attrs["boundary_semi_axes"])
    t = np.linspace(0, 2 * np.pi, 200)
    return [
        go.Scatter(x=x, y=y, mode="lines", line={"color": ROD_COLOUR}, name="flat footprint"),
        go.Scatter(
            x=a * np.cos(t),
            y=b * np.sin(t),
            mode="lines",
            line={"color": TARGET_COLOUR, "dash": "dash"},
            name="final boundary",
        ),
    ]


def _title(ds: xr.Dataset, source: str) -> str:
    a = ds.attrs
    head = f"{a['target_name']}, {2 * int(a['rods_per_direction'])} rods ({Path(source).name})"
    if not int(ds.converged):
        return (
            f"{head}<br>not converged ({a.get('reason', 'no reason recorded')}): no deployed shape"
        )
    fit = f"mean distance {1e3 * float(ds.mean_distance):.1f} mm; " if "mean_distance" in ds else ""
    check = a.get("fitness_check", "not recorded")
    return f"{head}<br>{fit}{utilisation_note(ds)}; check: {check}"


def viewer_figure(ds: xr.Dataset, source="dataset") -> go.Figure:
    """The viewer's figure (see the module docstring); ``source`` names the dataset."""
    fig = make_subplots(
        rows=1,
        cols=2,
        column_widths=[0.65, 0.35],
        specs=[[{"type": "scene"}, {"type": "xy"}]],
        subplot_titles=("deployed shell over the target", "flat footprint"),
    )
    fig.add_trace(_target_surface(ds), row=1, col=1)
    converged = bool(int(ds.converged))
    snapshots = _snapshot_traces(ds) if converged else []
    if converged:
        fig.add_trace(_shell_trace(ds), row=1, col=1)
        for _, trace in snapshots:
            fig.add_trace(trace, row=1, col=1)
    for trace in _footprint_traces(ds):
        fig.add_trace(trace, row=1, col=2)
    fig.update_layout(
        title={"text": _title(ds, str(source)), "font": {"size": 14}},
        scene={
            "aspectmode": "data",
            "xaxis_title": "x (m)",
            "yaxis_title": "y (m)",
            "zaxis_title": "z (m)",
        },
        legend={"orientation": "h", "x": 0.66, "y": -0.12},
        height=700,
        margin={"t": 90},
    )
    fig.update_xaxes(title_text="x (m)", row=1, col=2)
    fig.update_yaxes(title_text="y (m)", scaleanchor="x2", row=1, col=2)
    if snapshots:
        fig.update_layout(sliders=[_slider(len(fig.data), [label for label, _ in snapshots])])
    return fig


def _slider(n_traces: int, labels: list[str]) -> dict:
    """Steps through the snapshots (traces 2..) and the final, coloured shell (trace 1)."""
    n = len(labels)
    footprint = [True] * (n_traces - 2 - n)

    def visible(k: int | None) -> list[bool]:  # None: the final shell
        return [True, k is None, *[k == i for i in range(n)], *footprint]

    steps = [
        {"label": label, "method": "restyle", "args": [{"visible": visible(k)}]}
        for k, label in enumerate(labels)
    ]
    steps.append(
        {"label": "final (coloured)", "method": "restyle", "args": [{"visible": visible(None)}]}
    )
    return {
        "active": n,
        "steps": steps,
        "currentvalue": {"prefix": "buckling: "},
        "x": 0.0,
        "len": 0.6,
        "pad": {"t": 30},
    }


def write_viewer(ds: xr.Dataset, path, source="dataset") -> Path:
    """Write the viewer of ``ds`` as one self-contained HTML file at ``path`` (under a
    temporary name first, so a failed run leaves none)."""
    figure = viewer_figure(ds, source)
    (written,) = write_atomically(
        {Path(path): lambda tmp: figure.write_html(tmp, include_plotlyjs=True, full_html=True)}
    )
    return written

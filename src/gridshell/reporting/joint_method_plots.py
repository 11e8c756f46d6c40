"""Figure of the Fig. 9 joint-method study (:mod:`gridshell.studies.joint_methods`), and the
files it writes.

Wall time in s on a log axis, one panel per discretisation; nothing is simulated here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from gridshell.io import write_dataset
from gridshell.reporting.figures import save_figure
from gridshell.studies.joint_methods import FAILED, METHOD_LABELS, WRONG


def plot_solver_study(ds: xr.Dataset) -> Figure:
    """Fig. 9 style: per discretisation, grouped bars of wall time per (method, dt), one bar
    per k_s; wrong runs hatched, failed runs marked x and infinity."""
    names = list(ds.discretisation.values)
    fig = Figure(figsize=(7.5 * len(names), 4.5), layout="constrained")
    axes = fig.subplots(1, len(names), squeeze=False, sharey=True)[0]
    for ax, name in zip(axes, names, strict=True):
        _plot_panel(ax, ds.sel(discretisation=name))
    axes[0].set_ylabel("wall time [s]")
    colours = _stiffness_colours(ds.k_s.values)
    handles = [Patch(color=c, label=f"k_s = {k:g} EI") for k, c in colours.items()]
    handles += [
        Patch(color="0.5", label="mapping (no spring)"),
        Patch(facecolor="white", edgecolor="black", hatch="///", label="wrong shape"),
        Line2D([], [], color="red", marker="x", linestyle="none", label="failed (∞)"),
    ]
    fig.legend(handles=handles, loc="outside right upper")
    return fig


def _stiffness_colours(k_values) -> dict:
    palette = ["#4c72b0", "#55a868", "#dd8452", "#c44e52", "#8172b3", "#937860"]
    return {float(k): palette[i % len(palette)] for i, k in enumerate(k_values)}


def _plot_panel(ax, ds: xr.Dataset) -> None:
    """Bars of one discretisation: groups (method, dt), bars k_s; failed runs as a red x at the
    top of the axes."""
    colours = _stiffness_colours(ds.k_s.values)
    x, ticks, labels, failed_x, times = 0.0, [], [], [], []
    for method in ds.method.values:
        stiffness = ds.k_s.values if method != "shared" else ds.k_s.values[:1]
        for dt in ds.dt.values:
            first = x
            for k_s in stiffness:
                cell = ds.sel({"method": method, "k_s": k_s, "dt": dt})
                code = int(cell.outcome)
                colour = "0.5" if method == "shared" else colours[float(k_s)]
                if code == FAILED:
                    failed_x.append(x)
                else:
                    times.append(float(cell.wall_time))
                    ax.bar(
                        x,
                        times[-1],
                        width=0.8,
                        color=colour,
                        edgecolor="black",
                        hatch="///" if code == WRONG else None,
                    )
                x += 1.0
            ticks.append(0.5 * (first + x - 1.0))
            labels.append(f"{_short_label(method)}\nΔt = {_decade(dt)} s")
            x += 1.0 if len(stiffness) > 1 else 3.0  # room for the label of a lone bar
    ax.set_yscale("log")
    if times:
        ax.set_ylim(10.0 ** np.floor(np.log10(min(times) / 2)), 8.0 * max(times))
    top = ax.get_xaxis_transform()  # x in data, y in axes fraction
    for fx in failed_x:
        ax.plot(fx, 0.9, transform=top, marker="x", color="red", markersize=9)
        ax.text(fx, 0.94, "∞", transform=top, ha="center", color="red")
    ax.set_xticks(ticks, labels, fontsize=8)
    spring = [m for m in ds.method.values if m != "shared"]
    parts = [
        f"{int(ds.dofs.sel({'method': m}).max())} DOF {label}"
        for m, label in ((spring[0] if spring else None, "spring"), ("shared", "mapping"))
        if m in ds.method.values
    ]
    ax.set_title(f"{ds.discretisation.values}: {', '.join(parts)}", fontsize=9)


def _decade(value: float) -> str:
    """Compact scientific text, e.g. 1e-3."""
    mantissa, exponent = f"{value:.0e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def _short_label(method: str) -> str:
    return METHOD_LABELS[str(method)].split(" (")[0]


def write_solver_study(ds: xr.Dataset, out_dir) -> list[Path]:
    """Write the dataset (``solvers.nc``) and the figure (``solvers.png``, ``.pdf``) into
    ``out_dir``, each atomically; returns the paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [write_dataset(ds, out_dir / "solvers.nc")]
    return paths + save_figure(
        plot_solver_study(ds), [out_dir / "solvers.png", out_dir / "solvers.pdf"]
    )

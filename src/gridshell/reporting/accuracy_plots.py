"""Figures of the accuracy study (:mod:`gridshell.studies.accuracy`), and the files it writes.

Wall time per solve in s, node distances in mm and fitness errors in % on log axes; the
thresholds come from the dataset's attributes. Nothing is simulated here.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from gridshell.io import write_dataset
from gridshell.reporting.figures import save_figure
from gridshell.reporting.tables import write_table
from gridshell.studies.accuracy import (
    FAILED,
    KNOB_LABELS,
    KNOBS,
    OK,
    UNSTABLE,
    chosen_table,
    pareto_table,
)

KNOB_COLOURS = {
    "default": "black",
    "nodes_per_cell": "#4c72b0",
    "force_rtol": "#dd8452",
    "first_step": "#55a868",
    "growth": "#8172b3",
    "joint": "#c44e52",
    "model": "#937860",
    "solver": "#da8bc3",
    "grid": "#8c8c8c",
}
#: Legend entries of the marked points: label and Line2D style.
MARKS = (
    ("current default", dict(color="black", marker="o", markerfacecolor="none", markersize=12)),
    (
        "chosen (this target)",
        dict(color="gold", marker="*", markeredgecolor="black", markersize=12),
    ),
    ("chosen (all rankable)", dict(color="red", marker="D", markerfacecolor="none", markersize=10)),
    ("unstable", dict(color="0.3", marker="o", markerfacecolor="none")),
    ("failed", dict(color="red", marker="x")),
)


def plot_accuracy_study(ds: xr.Dataset) -> Figure:
    """Per target (columns): wall time against max node distance (top) and relative fitness
    error (bottom), log-log; colour = knob, front as a step line, thresholds dashed, default
    ringed, chosen starred, unstable hollow, failed as red x at the top."""
    names = [str(t) for t in ds.target.values]
    fig = Figure(figsize=(3.6 * len(names) + 2.2, 6.4), layout="constrained")
    axes = fig.subplots(2, len(names), squeeze=False)
    rows = (
        (
            "max_distance",
            "on_front",
            1e3,
            "max node distance [mm]",
            1e3 * float(ds.attrs["max_distance_m"]),
        ),
        (
            "fitness_rel_error",
            "on_front_fitness",
            1e2,
            "fitness error [%]",
            1e2 * float(ds.attrs["fitness_rtol"]),
        ),
    )
    for col, name in enumerate(names):
        t = ds.sel(target=name)
        for row, (var, front, scale, ylabel, threshold) in enumerate(rows):
            _plot_panel(
                axes[row, col],
                t,
                var,
                front,
                scale,
                threshold,
                int(ds.default_run),
                int(t.chosen_run_per_target),
                int(ds.chosen_run),
            )
            axes[row, col].set_ylabel(ylabel if col == 0 else "")
            axes[row, col].set_xlabel("wall time per solve [s]" if row == 1 else "")
        rank = "" if int(t.rankable) else " (not rankable)"
        axes[0, col].set_title(f"{name}{rank}", fontsize=10)
    used = [k for k in KNOBS if k in set(ds.knob.values)]
    handles = [
        Line2D([], [], color=KNOB_COLOURS[k], marker="o", linestyle="none", label=KNOB_LABELS[k])
        for k in used
    ]
    handles.append(
        Line2D([], [], color="black", linestyle="-", drawstyle="steps-post", label="Pareto front")
    )
    handles += [Line2D([], [], linestyle="none", label=label, **style) for label, style in MARKS]
    handles.append(Line2D([], [], color="0.4", linestyle="--", label="threshold"))
    fig.legend(handles=handles, loc="outside right upper", fontsize=8)
    return fig


def _plot_panel(
    ax,
    t: xr.Dataset,
    var: str,
    front: str,
    scale: float,
    threshold: float,
    default: int,
    chosen: int,
    overall: int,
) -> None:
    status, wall = t.status.values, t.wall_time.values
    error = scale * t[var].values
    floor = _floor(error)
    shown = np.where(np.isfinite(error), np.maximum(error, floor), np.nan)
    for knob in KNOBS:
        for code, face in ((OK, None), (UNSTABLE, "none")):
            pick = (t.knob.values == knob) & (status == code) & np.isfinite(shown)
            if pick.any():
                colour = KNOB_COLOURS[knob]
                ax.scatter(
                    wall[pick],
                    shown[pick],
                    s=18,
                    zorder=3,
                    edgecolors=colour,
                    facecolors=colour if face is None else face,
                )
    on = t[front].values.astype(bool)
    if on.any():
        order = np.argsort(wall[on])
        ax.plot(
            wall[on][order],
            shown[on][order],
            color="black",
            lw=0.8,
            drawstyle="steps-post",
            zorder=2,
        )
    for index, style in (
        (default, dict(marker="o", markerfacecolor="none", markersize=12, color="black")),
        (chosen, dict(marker="*", color="gold", markeredgecolor="black", markersize=13)),
        (overall, dict(marker="D", markerfacecolor="none", color="red", markersize=10)),
    ):
        if index >= 0 and np.isfinite(shown[index]):
            ax.plot(wall[index], shown[index], linestyle="none", zorder=4, **style)
    failed = status == FAILED
    if failed.any():
        ax.plot(
            wall[failed],
            np.full(failed.sum(), 0.92),
            "x",
            color="red",
            transform=ax.get_xaxis_transform(),
            zorder=4,
        )
    ax.axhline(threshold, color="0.4", linestyle="--", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.grid(True, which="major", alpha=0.3)


def _floor(values: np.ndarray) -> float:
    """Smallest value shown on a log axis: errors below (or at zero) are drawn there."""
    positive = values[np.isfinite(values) & (values > 0)]
    return float(positive.min()) if positive.size else 1e-6


def plot_cost(ds: xr.Dataset) -> Figure:
    """Wall time of the default static solve against free DOFs and against rods, log-log, with
    the fitted power laws."""
    fig = Figure(figsize=(8.5, 3.6), layout="constrained")
    axes = fig.subplots(1, 2)
    wall = ds.scaling_wall_time.values
    for ax, x, key, xlabel in (
        (axes[0], ds.scaling_free_dofs.values, "dofs", "free DOFs"),
        (axes[1], ds.rods.values, "rods", "rods"),
    ):
        ok = ds.scaling_status.values != FAILED
        left = np.array(["leaving an unstable" in r for r in ds.scaling_reason.values])
        ax.loglog(x[ok & ~left], wall[ok & ~left], "o", color="#4c72b0", label="solved")
        if (ok & left).any():
            ax.loglog(
                x[ok & left],
                wall[ok & left],
                "s",
                color="#dd8452",
                label="solved, first equilibrium unstable, left it",
            )
        if (~ok).any():
            ax.loglog(x[~ok], wall[~ok], "x", color="red", label="failed (time to failure)")
        p, c = float(ds[f"exponent_time_vs_{key}"]), float(ds[f"prefactor_time_vs_{key}"])
        if np.isfinite(p):
            xs = np.geomspace(x.min(), x.max(), 50)
            ax.loglog(xs, c * xs**p, "--", color="0.3", label=f"fit: time ∝ {xlabel}^{p:.2f}")
        ax.legend(fontsize=7)
        ax.set_xlabel(xlabel)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("wall time per solve [s]")
    study = json.loads(ds.attrs["study"])
    fig.suptitle(
        f"cost of the default static solve, {study['scaling_target']} (area-based initial designs)",
        fontsize=10,
    )
    return fig


def write_accuracy_study(ds: xr.Dataset, out_dir) -> list[Path]:
    """Write ``accuracy.nc`` (atomically), the figures ``accuracy.{png,pdf}`` and
    ``accuracy_cost.{png,pdf}``, and the tables ``accuracy_pareto.{csv,md}`` (Pareto points,
    default and chosen settings) and ``accuracy_chosen.{csv,md}`` into ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [write_dataset(ds, out_dir / "accuracy.nc")]
    for stem, fig in (("accuracy", plot_accuracy_study(ds)), ("accuracy_cost", plot_cost(ds))):
        paths += save_figure(fig, [out_dir / f"{stem}.png", out_dir / f"{stem}.pdf"])
    for stem, table in (
        ("accuracy_pareto", pareto_table(ds)),
        ("accuracy_chosen", chosen_table(ds)),
    ):
        write_table(table, out_dir / f"{stem}.csv", out_dir / f"{stem}.md")
        paths += [out_dir / f"{stem}.csv", out_dir / f"{stem}.md"]
    return paths

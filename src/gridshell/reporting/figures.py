"""Figures of the study in the style of the paper (matplotlib, Agg backend).

Every function takes datasets (a design history of :mod:`gridshell.optimize.history`, a
simulation dataset of :mod:`gridshell.io.datasets`) and one or more output paths; the format
follows each path's suffix (``.png`` raster at 200 dpi, ``.pdf`` vector). Nothing is simulated
here: the target surface drawn under a shell is rebuilt from the dataset's attributes.
Lengths are plotted in m.
"""

from __future__ import annotations

import json
import os
import uuid
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from gridshell.reporting.figure_parts import (
    box_3d,
    converged,
    draw_rods,
    failed_panel,
    failure_text,
    snapshot_groups,
    utilisation_bar,
)
from gridshell.surfaces import Target, target_from_config

DPI = 200
TARGET_COLOR = "tab:orange"
ROD_COLOR = "tab:blue"


def save_figure(fig, outs) -> list[Path]:
    """Save ``fig`` to one path or several (the format from each suffix) and close it. Each
    file is written under a temporary name in its folder and then renamed, so an interrupted
    run never leaves a truncated figure."""
    paths = [Path(outs)] if isinstance(outs, (str, Path)) else [Path(p) for p in outs]
    for path in paths:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.stem}.{uuid.uuid4().hex}{path.suffix}")
        try:
            fig.savefig(tmp, dpi=DPI, bbox_inches="tight")
            os.replace(tmp, path)
        finally:
            tmp.unlink(missing_ok=True)
    plt.close(fig)
    return paths


def dataset_target(ds: xr.Dataset) -> Target:
    """The target of a simulation dataset, from its ``target_*`` attributes."""
    a = ds.attrs
    if a["target_kind"] == "formula":
        semi = json.loads(a["boundary_semi_axes"])
        spec = {"formula": a["target_formula"], "a": semi[0], "b": semi[1]}
    else:
        spec = {"kind": a["target_kind"], "params": json.loads(a["target_params"])}
    return target_from_config(a["target_name"], spec)


def rod_nodes(ds: xr.Dataset) -> list[np.ndarray]:
    """Node indices of every rod, in order along the rod."""
    edges, edge_rod = ds.edge_nodes.values, ds.edge_rod.values
    out = []
    for r in range(ds.sizes["rod"]):
        e = edges[edge_rod == r]
        out.append(np.concatenate([e[:1, 0], e[:, 1]]))
    return out


def _title(ds: xr.Dataset) -> str:
    return f"{ds.attrs['target_name']}, {2 * int(ds.attrs['rods_per_direction'])} rods"


def _ellipse(a: float, b: float, k: int = 200) -> np.ndarray:
    t = np.linspace(0.0, 2.0 * np.pi, k)
    return np.column_stack([a * np.cos(t), b * np.sin(t)])


def _surface_grid(target: Target, k: int = 41):
    """Target heights on a polar grid over the final boundary (for translucent surfaces)."""
    r, t = np.meshgrid(np.linspace(0.0, 1.0, k), np.linspace(0.0, 2.0 * np.pi, 2 * k))
    x, y = target.a * r * np.cos(t), target.b * r * np.sin(t)
    return x, y, np.asarray(target.height(x, y), dtype=float)


def _draw_shell(
    ax,
    ds: xr.Dataset,
    positions: np.ndarray,
    target: Target | None,
    coloured: bool = False,
    z_range: tuple[float, float] | None = None,
) -> None:
    """Rods at ``positions`` (``coloured``: by utilisation), crossings, final boundary and the
    translucent target; ``z_range`` shares the height axis between panels."""
    if target is not None:
        x, y, z = _surface_grid(target)
        ax.plot_surface(x, y, z, color=TARGET_COLOR, alpha=0.25, linewidth=0, shade=False)
    draw_rods(ax, ds, positions, ROD_COLOR, rod_nodes(ds), coloured)
    crossing = ds.is_crossing.values.astype(bool)
    ax.scatter(*positions[crossing].T, s=6, color="k", depthshade=False)
    boundary = _ellipse(*json.loads(ds.attrs["boundary_semi_axes"]))
    ax.plot(boundary[:, 0], boundary[:, 1], 0.0, color="0.4", lw=0.8, ls="--")
    ax.set(xlabel="x (m)", ylabel="y (m)", zlabel="z (m)")
    box_3d(
        ax, np.vstack([positions, np.column_stack([boundary, np.zeros(len(boundary))])]), z_range
    )


def fitness_history(history: xr.Dataset, outs, initial: xr.Dataset | None = None) -> list[Path]:
    """Figs. 10a-14a: best fitness (eq. 22) so far against the generation, with the best of
    each generation, the initial guess's fitness and the final design's."""
    fig, ax = plt.subplots(figsize=(5, 3.5))
    gen = history.generation.values
    per_gen = np.where(np.isfinite(history.fitness.values), history.fitness.values, np.nan)
    has = np.isfinite(per_gen).any(axis=1)
    ax.plot(gen[has], np.nanmin(per_gen[has], axis=1), ".", color="0.6", label="best of generation")
    best = history.best_fitness_so_far.values
    ax.step(
        gen,
        np.where(np.isfinite(best), best, np.nan),
        where="post",
        color=ROD_COLOR,
        label="best so far",
    )
    if initial is not None and "fitness" in initial:
        ax.plot(
            0,
            float(initial.fitness),
            "s",
            color="k",
            label=f"initial guess {float(initial.fitness):.3g}",
        )
    if "final_fitness" in history and np.isfinite(float(history.final_fitness)):
        ax.plot(
            gen[-1],
            float(history.final_fitness),
            "*",
            ms=10,
            color="tab:red",
            label=f"final {float(history.final_fitness):.3g} ({len(gen)} generations)",
        )
    ax.set(
        xlabel="generation",
        ylabel=f"fitness ({history.fitness.attrs['units']})",
        yscale="log",
        title=f"{history.attrs['target_name']}, {int(history.attrs['rods'])}"
        f" rods, {history.attrs['optimizer']}",
    )
    ax.legend(fontsize=7)
    return save_figure(fig, outs)


def _draw_footprint(ax, ds: xr.Dataset, arrows: bool = True) -> None:
    rest = ds.rest_positions.values
    for nodes in rod_nodes(ds):
        ax.plot(rest[nodes, 0], rest[nodes, 1], color=ROD_COLOR, lw=1.0)
    ends = ds.rod_end_initial.values.reshape(-1, 3)
    final = ds.rod_end_final.values.reshape(-1, 3)
    order = np.argsort(np.arctan2(ends[:, 1], ends[:, 0]))
    outline = ends[np.append(order, order[0])]
    ax.plot(outline[:, 0], outline[:, 1], "k--", lw=0.8, label="footprint")
    ax.plot(ends[:, 0], ends[:, 1], "d", color=ROD_COLOR, ms=4)
    boundary = _ellipse(*json.loads(ds.attrs["boundary_semi_axes"]))
    ax.plot(boundary[:, 0], boundary[:, 1], color=TARGET_COLOR, lw=1.2, label="final boundary")
    ax.plot(final[:, 0], final[:, 1], "o", color=TARGET_COLOR, ms=3)
    if arrows:
        d = final - ends
        ax.quiver(
            ends[:, 0],
            ends[:, 1],
            d[:, 0],
            d[:, 1],
            angles="xy",
            scale_units="xy",
            scale=1.0,
            width=0.003,
            color="0.3",
        )
    ax.set(xlabel="x (m)", ylabel="y (m)", aspect="equal")


def footprint(ds: xr.Dataset, outs) -> list[Path]:
    """Figs. 10b-14b: flat rods, their ends (diamonds), the footprint outline (dashed), the
    final boundary and the displacement of every rod end onto it (arrows)."""
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    _draw_footprint(ax, ds)
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title(_title(ds))
    return save_figure(fig, outs)


def shell(ds: xr.Dataset, outs) -> list[Path]:
    """Figs. 10c-14c: the buckled gridshell over the translucent target surface, its rods
    coloured by utilisation where the dataset has it; a design that did not converge is a
    panel that says so."""
    fig = plt.figure(figsize=(6.5, 4.5))
    ax = fig.add_subplot(projection="3d")
    if not converged(ds):
        failed_panel(ax, ds, fontsize=11)
        ax.set_title(_title(ds))
        return save_figure(fig, outs)
    _draw_shell(ax, ds, ds.positions.values, dataset_target(ds), coloured=True)
    utilisation_bar(fig, ax, ds)
    rated = (
        f"\nlargest utilisation {float(ds.max_utilisation):.3g}" if "max_utilisation" in ds else ""
    )
    ax.set_title(
        f"{_title(ds)}: fitness {float(ds.fitness):.3g}, mean distance "
        f"{1e3 * float(ds.mean_distance):.1f} mm{rated}"
    )
    return save_figure(fig, outs)


def central_rod(ds: xr.Dataset, axis: int) -> np.ndarray | None:
    """Nodes of the rod lying in the plane y = 0 (``axis=0``, an x-rod) or x = 0 (``axis=1``)
    in the flat grid, None when there is none."""
    rest = ds.rest_positions.values
    for nodes in rod_nodes(ds):
        p = rest[nodes]
        if np.ptp(p[:, axis]) > 0 and np.abs(p[:, 1 - axis]).max() < 1e-9:
            return nodes
    return None


def profiles(ds: xr.Dataset, outs) -> list[Path]:
    """Figs. 10d-14d(e): the buckled rod in the plane y = 0 (and x = 0 for targets that are
    not symmetric under x <-> y) against the target curve."""
    target = dataset_target(ds)
    planes = [0] if target.symmetric else [0, 1]
    fig, axes = plt.subplots(1, len(planes), figsize=(5 * len(planes), 3), squeeze=False)
    pos = ds.positions.values
    for ax, axis in zip(axes[0], planes, strict=True):
        name, other = "xy"[axis], "xy"[1 - axis]
        half = target.a if axis == 0 else target.b
        s = np.linspace(-half, half, 201)
        xy = (s, np.zeros_like(s)) if axis == 0 else (np.zeros_like(s), s)
        ax.plot(s, target.height(*xy), color=TARGET_COLOR, lw=2, label="target")
        nodes = central_rod(ds, axis)
        if not converged(ds):
            ax.text(0, 0.5 * half, failure_text(ds, 60), ha="center", color="tab:red", fontsize=8)
        elif nodes is not None:
            ax.plot(
                pos[nodes, axis],
                pos[nodes, 2],
                "o-",
                color=ROD_COLOR,
                ms=3,
                lw=0.8,
                label="simulated rod",
            )
        ax.set(
            xlabel=f"{name} (m)",
            ylabel="z (m)",
            aspect="equal",
            title=f"{_title(ds)}: plane {other} = 0",
        )
        ax.legend(fontsize=7)
    return save_figure(fig, outs)


def snapshots(ds: xr.Dataset, outs) -> list[Path]:
    """Fig. 11: the gridshell at the recorded stages of the actuation."""
    if "snapshot_positions" not in ds:
        stages, label = [ds.positions.values], ["final"]
    else:
        stages, label = zip(*snapshot_groups(ds), strict=True)
    heights = np.concatenate([p[:, 2] for p in stages])
    fig = plt.figure(figsize=(3.4 * len(stages), 3.4))
    for i, (p, text) in enumerate(zip(stages, label, strict=True)):
        ax = fig.add_subplot(1, len(stages), i + 1, projection="3d")
        _draw_shell(ax, ds, p, None, z_range=(min(heights.min(), 0.0), heights.max()))
        ax.set_title(text, fontsize=9)
    status = "" if converged(ds) else "\n" + failure_text(ds, 90)
    fig.suptitle(f"{_title(ds)}: buckling sequence{status}")
    return save_figure(fig, outs)


def rod_study(datasets: Sequence[xr.Dataset], outs, reported: dict | None = None) -> list[Path]:
    """Fig. 15: footprints (top) and buckled shells over the target (bottom) for several rod
    counts of one target; ``reported`` maps rod counts to the paper's fitness (text). A design
    whose re-simulation fails a check (its ``fitness_check`` attribute) is marked not valid."""
    datasets = sorted(datasets, key=lambda d: int(d.attrs["rods_per_direction"]))
    k = len(datasets)
    fig = plt.figure(figsize=(3.8 * k, 7.5))
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.04, top=0.9, wspace=0.45, hspace=0.3)
    for i, ds in enumerate(datasets):
        rods = 2 * int(ds.attrs["rods_per_direction"])
        ax = fig.add_subplot(2, k, i + 1)
        _draw_footprint(ax, ds, arrows=False)
        ax.set_title(f"{rods} rods", fontsize=9)
        ax3 = fig.add_subplot(2, k, k + i + 1, projection="3d")
        if not converged(ds):
            failed_panel(ax3, ds, fontsize=8)
            continue
        _draw_shell(ax3, ds, ds.positions.values, dataset_target(ds))
        paper = "" if not reported or rods not in reported else f" (paper {reported[rods]})"
        check = ds.attrs.get("fitness_check", "ok")
        verdict = "" if check == "ok" else "\nnot valid: " + check.split(":")[0]
        ax3.set_title(f"fitness {float(ds.fitness):.3g}{paper}{verdict}", fontsize=8, pad=12)
    fig.suptitle(f"{datasets[0].attrs['target_name']}: rod-count study")
    return save_figure(fig, outs)


def optimizer_comparison(
    histories: Sequence[xr.Dataset], outs, wall_time: bool = False
) -> list[Path]:
    """Best fitness so far against forward simulations (and, with ``wall_time``, a second row
    against elapsed seconds), one column per target and rod count, one line per history
    (labelled by its ``label`` attribute, else optimizer and seed). A star marks the final
    (refined) design."""
    groups: dict[tuple, list] = {}
    for h in histories:
        groups.setdefault((h.attrs["target_name"], int(h.attrs["rods"])), []).append(h)
    keys = sorted(groups)
    axes_x = [("n_simulations", "forward simulations")] + (
        [("wall_time", "wall time [s]")] if wall_time else []
    )
    cols = len(keys) if wall_time else min(len(keys), 3)
    rows = len(axes_x) if wall_time else -(-len(keys) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
    panels = (
        [(axes[r, c], key, axes_x[r]) for r in range(rows) for c, key in enumerate(keys)]
        if wall_time
        else [(ax, key, axes_x[0]) for ax, key in zip(axes.flat, keys, strict=False)]
    )
    for ax, key, (variable, xlabel) in panels:
        for h in groups[key]:
            best = h.best_fitness_so_far.values
            label = h.attrs.get("label", f"{h.attrs['optimizer']} seed {int(h.attrs['seed'])}")
            x = h[variable].values
            line = ax.step(x, np.where(np.isfinite(best), best, np.nan), where="post", label=label)
            if "final_fitness" in h and np.isfinite(float(h.final_fitness)):
                end = int(h.total_simulations) if variable == "n_simulations" else x[-1]
                ax.plot(end, float(h.final_fitness), "*", ms=9, color=line[0].get_color())
        ax.set(
            xlabel=xlabel,
            ylabel="best fitness",
            xscale="log" if wall_time else "linear",
            yscale="log",
            title=f"{key[0]}, {key[1]} rods",
        )
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    fig.tight_layout()
    return save_figure(fig, outs)

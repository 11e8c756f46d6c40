"""Convergence sweep of the static forward solve over resolutions (for
``benchmarks/forward.py --sweep``).

Every area-based initial design of the four paper targets (10-26 rods) and, with ``--designs``,
the final designs of study results is solved at 2-32 edges per cell on the reference path, the
pipeline's reference re-simulation (config ``reference.coarse_nodes_per_cell: 4``): plain at 2
and 4 edges per cell, nested from the plain solve at 4 above. The plain solves at 8-32 are kept
for comparison.

*Same branch as at 4 edges per cell* is decided at equal resolution, where no discretisation
error separates two states: the coarser of the two equilibria, prolongated onto the finer network
(:func:`gridshell.mechanics.prolongation.prolongate`) and re-equilibrated there by Newton at
full actuation without bias (the nested solve), must be the finer one, within ``SAME_TOL`` at
every node (nearest mirror image: a symmetric grid's mirror twins are one branch). So a plain
solve at k is compared with the reference path at k, and the plain solve at 2 is re-equilibrated
at 4 and compared with the solve at 4. The reference path above 4 is that re-equilibration of the
4-edge state; there the test is that Newton stayed on the branch, again at equal resolution:
the state at k/2 on the path, re-equilibrated at k, must be the state at k (``chained_distance``;
above 8 edges per cell, since at 8 both are the re-equilibrated 4-edge state). The increments
between successive resolutions (k/2 prolongated onto k) and their ratios are reported, and the
distances from the prolongated 4-edge state (the 4-edge solve's discretisation error).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

import gridshell as gs
from gridshell.mechanics.prolongation import prolongate
from gridshell.mechanics.symmetry import symmetry_group
from gridshell.reporting.figures import dataset_target

PAPER = ("hemisphere", "paraboloid", "gaussian", "semi-ellipsoid")
INITIAL_N = (5, 7, 9, 11, 13)
RESOLUTIONS = (2, 4, 8, 16, 32)
#: Resolution whose equilibrium defines the branch, and the coarse resolution of the nested
#: reference path.
BASE = 4
#: Plain solves kept for comparison (edges per cell).
PLAIN = (8, 16, 32)
#: Largest node distance (m) between two equilibria at one resolution that count as one.
SAME_TOL = 1e-3


def initial_designs() -> list[tuple[str, gs.Design]]:
    """(label, design) of the area-based initial designs of the paper targets, 10-26 rods."""
    out = []
    for name in PAPER:
        target = gs.paper_target(name)
        out += [("initial", gs.Design(target, n, gs.initial_genes(target, n))) for n in INITIAL_N]
    return out


def study_designs(directory: Path) -> list[tuple[str, gs.Design]]:
    """(label, design) of every simulation dataset ``*.nc`` in ``directory`` (those written by
    ``gridshell simulate``: 1-D ``genes``, ``rods_per_direction``, ``final_angle_reading``,
    the target's attributes), labelled by file stem. Other datasets (design histories) are
    skipped; ValueError when none is left."""
    out = []
    for path in sorted(Path(directory).glob("*.nc")):
        with xr.open_dataset(path) as ds:
            if "rods_per_direction" not in ds.attrs or ds.genes.dims != ("gene",):
                continue
            design = gs.Design(
                dataset_target(ds),
                int(ds.attrs["rods_per_direction"]),
                ds.genes.values.astype(float),
                ds.attrs["final_angle_reading"],
            )
        out.append((path.stem, design))
    if not out:
        raise ValueError(
            f"--designs {directory}: no simulation dataset (with 'genes' and "
            "'rods_per_direction') among its *.nc files"
        )
    return out


def branch_distance(a, b) -> float:
    """Largest node distance (m) between two converged results of one layout: the coarser
    state prolongated onto the finer network, against the nearest mirror image of the finer."""
    coarse, fine = sorted((a, b), key=lambda r: r.network.n_nodes)
    start = prolongate(coarse.network, coarse.positions, fine.network)
    return min(
        float(np.linalg.norm(start - fine.positions[perm] @ g, axis=1).max())
        for g, perm in symmetry_group(fine.network)
    )


def status(result) -> str:
    if not result.converged:
        return "failed"
    return "ok" if result.stability.stable else "unstable"


def why(result) -> str:
    """What ended the solve and how the branch was chosen, in words."""
    text = f"{result.reason}; {result.stability.method}"
    return f"{text}; {result.selection}" if result.selection else text


def distance(a, b) -> float:
    """:func:`branch_distance` (m), NaN unless both converged."""
    return branch_distance(a, b) if a.converged and b.converged else np.nan


def energy(result) -> float:
    """Total energy (J) of a result."""
    return sum(result.energies.values())


def branch_at_coarsest(design: gs.Design, coarsest, base) -> str:
    """Whether the branch at 4 edges per cell exists at 2, in words: the 4-edge equilibrium
    sampled onto the 2-edge network (its spline at the 2-edge nodes' rest arc lengths; the
    prescribed ends where the 2-edge solve put them) and re-equilibrated there by Newton from
    it (as a warm start); that state carried back to 4 is or is not the 4-edge one."""
    start = prolongate(base.network, base.positions, coarsest.network)
    fixed = coarsest.network.fixed_nodes
    start[fixed] = coarsest.positions[fixed]
    settings = gs.SimulationSettings(nodes_per_cell=2)
    down = gs.simulate(design, settings, warm_start=replace(coarsest, positions=start))
    if not down.converged or not down.selection.startswith("warm start"):
        return f"; the branch at {BASE} sampled at 2: Newton failed ({down.selection})"
    back = gs.simulate(
        design, replace(settings, nodes_per_cell=BASE, coarse_nodes_per_cell=2), coarse=down
    )
    gap = distance(back, base)
    found = (
        "the branch exists at 2 edges per cell"
        if gap <= SAME_TOL
        else "Newton at 2 edges per cell leaves that branch"
    )
    return (
        f"; the branch at {BASE} sampled at 2 and re-equilibrated: {status(down)}, energy "
        f"{energy(down):.5g} J against {energy(coarsest):.5g} J here, {1e3 * gap:.3g} mm from "
        f"that branch back at {BASE}: {found}"
    )


def chained_distance(design: gs.Design, path: dict, k: int) -> float:
    """Distance (m, NaN unless both converged; NaN at ``2 * BASE``, where the two are one
    solve) at k edges per cell between the reference path's state ``path[k]`` and the state at
    k/2, ``path[k // 2]``, re-equilibrated at k by Newton (a nested solve from it): within
    ``SAME_TOL`` Newton from either resolution finds one equilibrium, so the path stayed on the
    branch between k/2 and k."""
    if k // 2 == BASE:
        return np.nan
    settings = gs.SimulationSettings(nodes_per_cell=k, coarse_nodes_per_cell=k // 2)
    return distance(gs.simulate(design, settings, coarse=path[k // 2]), path[k])


def branch_word(to_branch: float) -> str:
    """``same`` within SAME_TOL at equal resolution, ``other`` beyond, ``undecided`` without a
    distance (a solve did not converge)."""
    if np.isnan(to_branch):
        return "undecided"
    return "same" if to_branch <= SAME_TOL else "other"


def row(label, design, k, solve, result, base, branch, to_branch=np.nan, **extra) -> dict:
    """One solve: status, branch, distance to the prolongated 4-edge state (``base``) and at
    equal resolution to the branch at 4 (``to_branch``, m; on the reference path above 8 edges
    per cell, to the state at k/2 re-equilibrated at k), and ``extra`` (the reference path's
    increment and its ratio to the one below, m and -; a ``note`` for the reason)."""
    note = extra.pop("note", "")
    increment = extra.pop("increment", np.nan)
    return dict(
        design=label,
        target=design.target.name,
        rods=2 * design.n,
        edges_per_cell=k,
        solve=solve,
        status=status(result),
        branch=branch,
        to_4_mm=1e3 * (0.0 if result is base else distance(result, base)),
        same_resolution_mm=1e3 * to_branch,
        increment_mm=1e3 * increment,
        increment_ratio=extra.pop("ratio", np.nan),
        energy_J=energy(result),
        fitness=result.fit.fitness,
        iterations=result.iterations,
        wall_s=result.wall_time,
        reason=why(result) + note,
    )


def sweep_design(label: str, design: gs.Design) -> list[dict]:
    """Rows of one design: the reference path at every resolution, then the plain solves."""
    settings = gs.SimulationSettings
    coarsest = gs.simulate(design, settings(nodes_per_cell=2))
    base = gs.simulate(design, settings(nodes_per_cell=BASE))
    path = {2: coarsest, BASE: base}
    lifted = gs.simulate(design, settings(nodes_per_cell=BASE, coarse_nodes_per_cell=2), coarsest)
    to_branch = distance(lifted, base)
    note = (
        f"; re-equilibrated at {BASE} edges per cell: {lifted.reason}, {status(lifted)}, "
        f"energy {energy(lifted):.5g} J (the solve at {BASE}: {energy(base):.5g} J)"
    )
    if branch_word(to_branch) == "other":
        note += branch_at_coarsest(design, coarsest, base)
    rows = [
        row(
            label,
            design,
            2,
            "reference",
            coarsest,
            base,
            branch_word(to_branch),
            to_branch,
            note=note,
        ),
        row(
            label, design, BASE, "reference", base, base, "same" if base.converged else "undecided"
        ),
    ]
    previous = np.nan
    for k in RESOLUTIONS:
        if k > BASE:
            path[k] = gs.simulate(
                design, settings(nodes_per_cell=k, coarse_nodes_per_cell=BASE), coarse=base
            )
            increment = distance(path[k], path[k // 2])
            chained = chained_distance(design, path, k)
            if k // 2 == BASE:  # path[k] is the re-equilibrated 4-edge state itself
                branch = "same" if path[k].converged else "undecided"
            else:
                branch = {"same": "same", "other": "jump"}.get(branch_word(chained), "undecided")
            rows.append(
                row(
                    label,
                    design,
                    k,
                    "reference",
                    path[k],
                    base,
                    branch,
                    chained,
                    increment=increment,
                    ratio=increment / previous,
                )
            )
            previous = increment
    for k in PLAIN:
        result = gs.simulate(design, settings(nodes_per_cell=k))
        to_branch = distance(result, path[k])
        rows.append(row(label, design, k, "plain", result, base, branch_word(to_branch), to_branch))
    return rows


def sweep(designs: list[tuple[str, gs.Design]]) -> pd.DataFrame:
    """The long table: one row per design, resolution and solve (``reference``: plain at 2 and
    4, nested from 4 above; ``plain``)."""
    rows = []
    for label, design in designs:
        rows += sweep_design(label, design)
        print(f"sweep: {label} {design.target.name} {2 * design.n} rods done", flush=True)
    return pd.DataFrame(rows)


def cell(r) -> str:
    """``ok`` converged, stable and on the branch at 4 edges per cell, with the distance from
    the prolongated 4-edge state (mm); ``other`` stable on another branch, with the distance at
    equal resolution; ``jump`` stable but not the state at k/2 re-equilibrated at k, with the
    increment from k/2 (mm); ``ok?`` stable, branch undecided; ``unstable``; ``failed``."""
    if r.status != "ok":
        return r.status
    word, value = {
        "same": ("ok", r.to_4_mm),
        "other": ("other", r.same_resolution_mm),
        "jump": ("jump", r.increment_mm),
        "undecided": ("ok?", np.nan),
    }[r.branch]
    return word if np.isnan(value) or value == 0 else f"{word} {value:.3g}"


def verdict(group: pd.DataFrame) -> str:
    """``ok`` when the reference path converges to a stable state on the branch at 4 edges per
    cell at every resolution, else what happened where."""
    path = group[group.solve == "reference"]
    bad = path[(path.status != "ok") | (path.branch != "same")]
    if bad.empty:
        return "ok"
    return "; ".join(f"{cell(r).split()[0]} at {r.edges_per_cell}" for r in bad.itertuples())


def wide_table(long: pd.DataFrame) -> pd.DataFrame:
    """One row per design: the reference path's cells, the verdict, the plain solves' cells."""
    keys = ["design", "target", "rods"]
    shown = long.assign(
        column=np.where(long.solve == "reference", "ref ", "plain ")
        + "@ "
        + long.edges_per_cell.astype(str),
        cell=[cell(r) for r in long.itertuples()],
    )
    wide = shown.pivot(index=keys, columns="column", values="cell")
    wide["verdict"] = long.groupby(keys).apply(verdict, include_groups=False)
    order = [f"ref @ {k}" for k in RESOLUTIONS] + ["verdict"] + [f"plain @ {k}" for k in PLAIN]
    return wide[order].reindex(long[keys].drop_duplicates()).reset_index()


def failure_table(long: pd.DataFrame) -> pd.DataFrame:
    """Every solve that did not end stable on the branch at 4 edges per cell, with its
    reason."""
    bad = long[(long.status != "ok") | (long.branch != "same")]
    columns = ["design", "target", "rods", "edges_per_cell", "solve", "status", "branch"]
    return bad[[*columns, "to_4_mm", "same_resolution_mm", "energy_J", "reason"]]


def distance_table(long: pd.DataFrame) -> pd.DataFrame:
    """Per solve and resolution (the solve at 4 left out), over the converged states: how
    many, how many on the branch at 4 and on another; on the branch, the largest distance from
    the prolongated 4-edge state and the largest distance at equal resolution (mm); on another,
    the smallest distance at equal resolution (mm); the largest increment ratio."""
    converged = long[(long.status != "failed") & (long.edges_per_cell != BASE)]
    out = []
    for (solve, k), group in converged.groupby(["solve", "edges_per_cell"], sort=False):
        same = group[group.branch == "same"]
        other = group[group.branch == "other"]
        out.append(
            dict(
                solve=solve,
                edges_per_cell=k,
                converged=len(group),
                same_branch=len(same),
                other_branch=len(other),
                largest_to_4_mm=same.to_4_mm.max(),
                largest_same_resolution_mm=same.same_resolution_mm.max(),
                smallest_other_mm=other.same_resolution_mm.min(),
                largest_increment_ratio=group.increment_ratio.max(),
            )
        )
    return pd.DataFrame(out)

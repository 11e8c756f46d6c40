"""Convergence sweep of the static forward solve over resolutions (for
``benchmarks/forward.py --sweep``).

Every area-based initial design of the four paper targets (10-26 rods) and, with ``--designs``,
the final designs of study results is solved at 2-32 edges per cell on the reference path, the
pipeline's reference re-simulation (config ``reference.coarse_nodes_per_cell: 4``): plain at 2
and 4 edges per cell, nested from the plain solve at 4 above. The plain solves at 8-32 are kept
for comparison.

A state is on the *same branch* as the solve at 4 edges per cell when the coarser of the two
states, prolongated onto the finer network (:func:`gridshell.mechanics.prolongation.prolongate`,
a spline in rest arc length through the coarse nodes), lies within ``BRANCH_TOL`` of the finer
one at every node, for the nearest mirror image of the finer one (a symmetric grid's mirror twins
are one branch). The distance of two resolutions of one equilibrium is their discretisation
error (millimetres); the table of distances (:func:`distance_table`) shows the gap between
those and the distances of distinct equilibria.
"""

from __future__ import annotations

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
#: Largest node distance (m) between two states on the same branch.
BRANCH_TOL = 0.02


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


def row(label, design, k, solve, result, base) -> dict:
    distance = np.nan
    if result.converged and base.converged:
        distance = 0.0 if result is base else branch_distance(result, base)
    return dict(
        design=label,
        target=design.target.name,
        rods=2 * design.n,
        edges_per_cell=k,
        solve=solve,
        status=status(result),
        to_base_mm=1e3 * distance,
        same_branch=bool(distance <= BRANCH_TOL),
        energy_J=sum(result.energies.values()),
        energy_at_4_J=sum(base.energies.values()),
        fitness=result.fit.fitness,
        iterations=result.iterations,
        wall_s=result.wall_time,
        reason=why(result),
    )


def sweep_design(label: str, design: gs.Design) -> list[dict]:
    """Rows of one design: the reference path at every resolution, then the plain solves."""
    plain = {k: gs.simulate(design, gs.SimulationSettings(nodes_per_cell=k)) for k in (2, BASE)}
    base = plain[BASE]
    rows = [row(label, design, k, "reference", plain[k], base) for k in (2, BASE)]
    for k in RESOLUTIONS:
        if k > BASE:
            settings = gs.SimulationSettings(nodes_per_cell=k, coarse_nodes_per_cell=BASE)
            result = gs.simulate(design, settings, coarse=base)
            rows.append(row(label, design, k, "reference", result, base))
    for k in PLAIN:
        result = gs.simulate(design, gs.SimulationSettings(nodes_per_cell=k))
        rows.append(row(label, design, k, "plain", result, base))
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
    """``ok`` converged, stable and on the branch at 4 edges per cell, ``other`` converged and
    stable on another branch, ``unstable``, ``failed``; with the distance to the branch at 4
    (mm) where there is one."""
    word = r.status
    if word == "ok" and not r.same_branch:
        word = "other"
    return word if np.isnan(r.to_base_mm) or r.to_base_mm == 0 else f"{word} {r.to_base_mm:.3g}"


def verdict(group: pd.DataFrame) -> str:
    """``ok`` when the reference path converges to a stable state on the branch at 4 edges per
    cell at every resolution, else what happened where."""
    path = group[group.solve == "reference"]
    bad = path[(path.status != "ok") | ~path.same_branch]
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
    """Every solve that did not end stable on the branch at 4 edges per cell, with its reason."""
    bad = long[(long.status != "ok") | ~long.same_branch]
    columns = ["design", "target", "rods", "edges_per_cell", "solve", "status", "to_base_mm"]
    return bad[[*columns, "energy_J", "energy_at_4_J", "reason"]]


def distance_table(long: pd.DataFrame) -> pd.DataFrame:
    """Per solve and resolution, over the converged states (the solve at 4 itself left out):
    how many, the largest distance to the branch at 4 at or below ``BRANCH_TOL`` and the
    smallest above it (mm)."""
    converged = long[long.to_base_mm.notna() & (long.edges_per_cell != BASE)]
    out = []
    for (solve, k), group in converged.groupby(["solve", "edges_per_cell"], sort=False):
        near = group.to_base_mm[group.same_branch]
        far = group.to_base_mm[~group.same_branch]
        out.append(
            dict(
                solve=solve,
                edges_per_cell=k,
                converged=len(group),
                same_branch=len(near),
                largest_same_mm=near.max() if len(near) else np.nan,
                other_branch=len(far),
                smallest_other_mm=far.min() if len(far) else np.nan,
            )
        )
    return pd.DataFrame(out)

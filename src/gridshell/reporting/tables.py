"""Tables of the study from design histories and simulation datasets (pandas).

- :func:`table2`: the best chromosome of every design, one column per design, genes as rows
  (the paper's Table 2; radii in m, angles in rad).
- :func:`summary`: one row per target × rod count × optimizer × seed: fitness (eq. 22, both
  readings of R_eq, node and station means) at search and reference fidelity, distances to the
  target (mm, and the largest station distance relative to R_eq, the rod-loop measure), strain,
  stability, simulations and wall time, next to the paper's reported fitness and, for the
  10-rod paper targets, the paper's own Table 2 design re-simulated at the same settings; the
  goal and whether the run is valid and meets it.
- :func:`design_summary`: what a reader needs, one row per design (target × rod count ×
  optimizer) over its seeds: fitness at the reference resolution (best / median / worst with
  several seeds), goal, how many seeds meet it and are valid, why the others are not, the
  largest station distance relative to R_eq, simulations and time.

A run is *valid* when the search's checks pass at the reference resolution (converged, stable,
GC7, strain at most the limit, no rod loop: no station farther than ``LOOP_DISTANCE_REL`` R_eq
from the target). The *goal* is the lower of the paper's printed
fitness and that of the paper's own Table 2 design re-simulated at the same fidelity, where
that design passes the same checks; for rod counts without a Table 2 design, the paper's
printed value ("about 0.12" reads 0.12).

:func:`write_table` writes a table as CSV and Markdown; :func:`write_summary` the runs as CSV
and the design summary as Markdown.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from gridshell.design.design import paper_reference
from gridshell.surfaces import PAPER_TARGETS, paper_target


def _label(ds: xr.Dataset) -> str:
    return f"{ds.attrs['target_name']} ({rod_count(ds)} rods)"


def _best_per_design(references: Sequence[xr.Dataset]) -> list[xr.Dataset]:
    """The reference dataset of lowest fitness for each target and rod count."""
    best: dict[tuple, xr.Dataset] = {}
    for ds in references:
        key = (ds.attrs["target_name"], rod_count(ds))
        if key not in best or float(ds.fitness) < float(best[key].fitness):
            best[key] = ds
    return [best[k] for k in sorted(best, key=lambda k: (k[1], k[0]))]


def table2(references: Sequence[xr.Dataset]) -> pd.DataFrame:
    """Best genes of every target and rod count (gene name × design)."""
    columns = {
        _label(ds): pd.Series(ds.genes.values, index=[str(g) for g in ds.gene.values])
        for ds in _best_per_design(references)
    }
    table = pd.DataFrame(columns)
    table.index.name = "gene"
    return table


def rod_count(ds: xr.Dataset) -> int:
    """Total rods of a simulation dataset."""
    return 2 * int(ds.attrs["rods_per_direction"])


def printed_fitness(ds: xr.Dataset) -> float | str:
    """The paper's reported eq. (22) fitness for the design of simulation dataset ``ds`` when
    its target is a paper target with the paper's parameters ("" otherwise)."""
    kind, rods = ds.attrs["target_kind"], rod_count(ds)
    if (
        kind not in PAPER_TARGETS
        or json.loads(ds.attrs["target_params"]) != paper_target(kind).params
    ):
        return ""
    reported = paper_reference()["reported_fitness"]
    if rods == 10:
        return reported[kind]["final"]
    return reported.get(f"{kind}_by_rods", {}).get(rods, "")


def paper_number(value) -> float:
    """A reported fitness as a number: 0.15 -> 0.15, "about 0.12" -> 0.12, "" -> NaN."""
    if isinstance(value, (int, float)):
        return float(value)
    found = re.search(r"\d*\.?\d+(?:[eE][-+]?\d+)?", str(value))
    return float(found.group()) if found else np.nan


def _finite(value) -> float:
    value = float(value)
    return value if np.isfinite(value) else np.nan


def verdict(reference: xr.Dataset) -> tuple[bool, str]:
    """(valid, why not) of a design at reference fidelity: the search's checks there, rod loops
    included (attribute ``fitness_check``)."""
    check = reference.attrs.get("fitness_check", "")
    return check == "ok", "" if check == "ok" else check or "not checked"


def summary_row(history: xr.Dataset, reference: xr.Dataset, initial: xr.Dataset) -> dict:
    """One summary row for a run (distances in mm, strain and relative distances in %, time
    in s)."""
    valid, why = verdict(reference)
    return {
        "target": reference.attrs["target_name"],
        "rods": rod_count(reference),
        "optimizer": history.attrs["optimizer"],
        "seed": int(history.attrs["seed"]),
        "initial fitness": _finite(initial.fitness),
        "final fitness (search)": _finite(history.final_fitness),
        "fitness (eq. 22)": _finite(reference.fitness),
        "fitness (printed R_eq)": _finite(reference.fitness_printed_req),
        "station fitness": _finite(reference.station_fitness),
        "paper fitness": printed_fitness(reference),
        "mean distance [mm]": 1e3 * float(reference.mean_distance),
        "max distance [mm]": 1e3 * float(reference.max_distance),
        "station max distance [mm]": 1e3 * float(reference.station_max_distance),
        "max distance / R_eq [%]": 100 * float(reference.station_max_distance_rel),
        "rod loop": "yes" if int(reference.rod_loop) else "no",
        "max strain [%]": 100 * float(reference.max_abs_strain),
        "max utilisation": _finite(reference.max_utilisation)
        if "max_utilisation" in reference
        else np.nan,
        "stable": "yes" if int(reference.stable) else "no",
        "generations": int(history.sizes["generation"]),
        "simulations": int(history.total_simulations),
        "wall time [s]": float(history.wall_time[-1]),
        "final reason": str(history.final_fitness.attrs.get("reason", "")),
        "valid": "yes" if valid else "no",
        "why not": why,
    }


def goal_columns(
    history: xr.Dataset, reference: xr.Dataset, table2: xr.Dataset | None, valid: bool
) -> dict:
    """Our design against the goal, at search and at reference fidelity.

    At each fidelity the goal is the lower of the paper's printed fitness and the eq. (22)
    fitness of the paper's own design re-simulated at that fidelity, where that design exists
    and passes the search's checks; ours (``valid`` at reference fidelity, valid by
    construction at search fidelity) meets it when it is valid and at or below it."""
    printed = paper_number(printed_fitness(reference))
    if not np.isfinite(printed):
        return {}
    ours = {"search": float(history.final_fitness), "reference": float(reference.fitness)}
    own = {}
    if table2 is not None:
        own = {
            "search": (float(table2.attrs["search_fitness"]), table2.attrs["search_fitness_check"]),
            "reference": (float(table2.fitness), table2.attrs.get("fitness_check", "")),
        }
    columns = {}
    for fidelity, ok in (("search", True), ("reference", valid)):
        goal = printed
        if fidelity in own:
            value, check = own[fidelity]
            columns |= {
                f"Table 2 design ({fidelity})": value,
                f"Table 2 design valid ({fidelity})": check,
            }
            goal = min(printed, value) if check == "ok" else printed
        columns |= {
            f"goal ({fidelity})": goal,
            f"meets goal ({fidelity})": "yes" if ok and ours[fidelity] <= goal else "no",
        }
    return columns


def summary(
    histories: Sequence[xr.Dataset],
    references: Sequence[xr.Dataset],
    initials: Sequence[xr.Dataset],
    table2: Sequence[xr.Dataset] = (),
) -> pd.DataFrame:
    """Summary of every run; ``histories[i]`` and ``references[i]`` belong to one run, initial
    guesses are matched by target and rod count, the paper's Table 2 designs (``table2``,
    re-simulated at reference fidelity) by target for the 10-rod runs."""
    start = {(ds.attrs["target_name"], rod_count(ds)): ds for ds in initials}
    own = {ds.attrs["target_name"]: ds for ds in table2}
    rows = []
    for h, r in zip(histories, references, strict=True):
        name = r.attrs["target_name"]
        row = summary_row(h, r, start[(name, rod_count(r))])
        table2_design = own.get(name) if rod_count(r) == 10 else None
        rows.append(row | goal_columns(h, r, table2_design, row["valid"] == "yes"))
    return pd.DataFrame(rows)


def _spread(values: pd.Series) -> str:
    """One value, or best / median / worst of several (4 significant digits)."""
    if len(values) == 1:
        return f"{values.iloc[0]:.4g}"
    return " / ".join(f"{v:.4g}" for v in (values.min(), values.median(), values.max()))


def _count(flags: pd.Series) -> str:
    """ "yes"/"no" for one run, "k of n" for several."""
    if len(flags) == 1:
        return str(flags.iloc[0])
    return f"{int((flags == 'yes').sum())} of {len(flags)}"


def design_summary(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per design (target, rods, optimizer) of the run summary :func:`summary`, in its
    order: fitness at the reference resolution (best / median / worst over seeds), goal, meets
    goal and valid (counts over seeds), why not (each distinct reason with its seeds), the
    largest station distance / R_eq (worst seed), simulations and search time (median over
    seeds)."""
    rows = []
    for (target, rods, optimizer), g in runs.groupby(["target", "rods", "optimizer"], sort=False):
        goal = g["goal (reference)"].iloc[0] if "goal (reference)" in g else np.nan
        why = [
            f"{reason} (seed {', '.join(str(s) for s in sub.seed)})" if len(g) > 1 else reason
            for reason, sub in g[g["why not"] != ""].groupby("why not", sort=False)
        ]
        rows.append(
            {
                "target": target,
                "rods": rods,
                "optimizer": optimizer,
                "seeds": len(g),
                "fitness": _spread(g["fitness (eq. 22)"]),
                "goal": goal,
                "meets goal": _count(g["meets goal (reference)"])
                if "meets goal (reference)" in g and np.isfinite(goal)
                else "",
                "valid": _count(g["valid"]),
                "why not": "; ".join(why),
                "max distance / R_eq [%]": g["max distance / R_eq [%]"].max(),
                "simulations": int(g["simulations"].median()),
                "time [s]": float(g["wall time [s]"].median()),
            }
        )
    return pd.DataFrame(rows)


def write_table(table: pd.DataFrame, csv_path, markdown_path, index: bool = False) -> None:
    """Write ``table`` as CSV and as a Markdown table (4 significant digits)."""
    table.to_csv(csv_path, index=index)
    Path(markdown_path).write_text(
        table.to_markdown(index=index, floatfmt=".4g") + "\n", encoding="utf-8"
    )


def write_summary(runs: pd.DataFrame, csv_path, markdown_path) -> None:
    """Every run (``runs``, :func:`summary`) as CSV; the design summary as Markdown."""
    runs.to_csv(csv_path, index=False)
    Path(markdown_path).write_text(
        design_summary(runs).to_markdown(index=False, floatfmt=".4g") + "\n", encoding="utf-8"
    )

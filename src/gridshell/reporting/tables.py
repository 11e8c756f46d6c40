"""Tables of the study from design histories and simulation datasets (pandas).

- :func:`table2`: the best chromosome of every design, one column per design, genes as rows
  (the paper's Table 2; radii in m, angles in rad).
- :func:`summary`: one row per target × rod count × optimizer × seed: fitness (eq. 22, both
  readings of R_eq) at search and reference fidelity, node-to-surface distances (mm), strain,
  stability, simulations and wall time, next to the paper's reported fitness and, for the
  10-rod paper targets, the paper's own Table 2 design re-simulated at the same settings and
  whether ours meets the lower of the two.

:func:`write_table` writes a table as CSV and Markdown.
"""

from __future__ import annotations

import json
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


def _finite(value) -> float:
    value = float(value)
    return value if np.isfinite(value) else np.nan


def summary_row(history: xr.Dataset, reference: xr.Dataset, initial: xr.Dataset) -> dict:
    """One summary row for a run (distances in mm, strain in %, time in s)."""
    return {
        "target": reference.attrs["target_name"],
        "rods": rod_count(reference),
        "optimizer": history.attrs["optimizer"],
        "seed": int(history.attrs["seed"]),
        "initial fitness": _finite(initial.fitness),
        "final fitness (search)": _finite(history.final_fitness),
        "fitness (eq. 22)": _finite(reference.fitness),
        "fitness (printed R_eq)": _finite(reference.fitness_printed_req),
        "paper fitness": printed_fitness(reference),
        "mean distance [mm]": 1e3 * float(reference.mean_distance),
        "max distance [mm]": 1e3 * float(reference.max_distance),
        "max strain [%]": 100 * float(reference.max_abs_strain),
        "stable": "yes" if int(reference.stable) else "no",
        "generations": int(history.sizes["generation"]),
        "simulations": int(history.total_simulations),
        "wall time [s]": float(history.wall_time[-1]),
        "final reason": str(history.final_fitness.attrs.get("reason", "")),
    }


def goal_columns(history: xr.Dataset, reference: xr.Dataset, table2: xr.Dataset | None) -> dict:
    """Our design against the paper's Table 2 design, at search and at reference fidelity.

    At each fidelity the goal is the lower of the paper's printed fitness and the eq. (22)
    fitness of the paper's own design re-simulated at that fidelity, where that design passes
    the search's checks; ours meets it when it is valid and at or below it. ``valid`` is the
    verdict on our design at reference fidelity."""
    printed = printed_fitness(reference)
    columns = {"valid": reference.attrs.get("fitness_check", "")}
    if table2 is None or printed == "":
        return columns
    fidelities = (
        (
            "search",
            float(history.final_fitness),
            True,
            float(table2.attrs["search_fitness"]),
            table2.attrs["search_fitness_check"],
        ),
        (
            "reference",
            float(reference.fitness),
            columns["valid"] == "ok",
            float(table2.fitness),
            table2.attrs.get("fitness_check", ""),
        ),
    )
    for fidelity, ours, ours_valid, own, own_check in fidelities:
        goal = min(float(printed), own) if own_check == "ok" else float(printed)
        columns |= {
            f"Table 2 design ({fidelity})": own,
            f"Table 2 design valid ({fidelity})": own_check,
            f"goal ({fidelity})": goal,
            f"meets goal ({fidelity})": "yes" if ours_valid and ours <= goal else "no",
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
        rows.append(
            summary_row(h, r, start[(name, rod_count(r))])
            | goal_columns(h, r, own.get(name) if rod_count(r) == 10 else None)
        )
    return pd.DataFrame(rows)


def write_table(table: pd.DataFrame, csv_path, markdown_path, index: bool = False) -> None:
    """Write ``table`` as CSV and as a Markdown table (4 significant digits)."""
    table.to_csv(csv_path, index=index)
    Path(markdown_path).write_text(
        table.to_markdown(index=index, floatfmt=".4g") + "\n", encoding="utf-8"
    )

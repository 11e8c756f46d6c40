"""Where the documentation's generated tables come from (see :mod:`.docs_tables`).

:data:`SOURCES` maps a snapshot name to the file a generator writes in its run directory and
the command that writes it. Most generators write Markdown; for datasets without a Markdown
table the renderers here build one with pandas from the dataset's own variables, or with the
library's table functions, so no number is typed by hand.
"""

from __future__ import annotations

import datetime as dt
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

STUDY = "snakemake -c2 (config/config.yaml)"
TIMBER = "snakemake -c2 --configfile config/timber.yaml"
SEEDS = "snakemake -c2 --configfile config/seeds.yaml"
NEW_TARGETS = "snakemake -c1 --configfile config/new-targets.yaml"
NEW_TARGETS_4X = "snakemake -c1 --configfile config/new-targets.yaml config/budget-4x.yaml"


@dataclass(frozen=True)
class Source:
    """Where a generated table lives in a run directory, the command that writes it, and how
    to turn it into Markdown (None: the file is Markdown already)."""

    path: str
    command: str
    render: Callable[[Path], str] | None = None


def _solver_study(path: Path) -> str:
    import xarray as xr

    from gridshell.studies.joint_methods import study_table

    return study_table(xr.load_dataset(path)).to_markdown(index=False, floatfmt=".4g")


def _accuracy_cost(path: Path) -> str:
    """Cost of the default static solve against rod count, with the fitted exponents."""
    import pandas as pd
    import xarray as xr

    ds = xr.load_dataset(path)
    table = pd.DataFrame(
        {
            "rods": ds.rods.values,
            "free DOFs": ds.scaling_free_dofs.values,
            "unknowns (symmetry)": ds.scaling_unknowns.values,
            "wall [ms]": 1e3 * ds.scaling_wall_time.values,
            "CPU [ms]": 1e3 * ds.scaling_cpu_time.values,
        }
    )
    return table.to_markdown(index=False, floatfmt=".4g")


def _accuracy_exponents(path: Path) -> str:
    """Power laws fitted to the cost against rod count (least squares on logs)."""
    import pandas as pd
    import xarray as xr

    ds = xr.load_dataset(path)
    return pd.DataFrame(
        {
            "fit": ["wall time ∝ free DOFs^p", "CPU time ∝ free DOFs^p", "wall time ∝ rods^p"],
            "p": [
                float(ds.exponent_time_vs_dofs),
                float(ds.exponent_cpu_time_vs_dofs),
                float(ds.exponent_time_vs_rods),
            ],
        }
    ).to_markdown(index=False, floatfmt=".3g")


def _accuracy_reference(path: Path) -> str:
    """The accuracy study's reference: its own error (a second solve at a coarser K), its
    strain, and whether the target decides the choice (rankable)."""
    import pandas as pd
    import xarray as xr

    ds = xr.load_dataset(path)
    return pd.DataFrame(
        {
            "target": ds.target.values,
            "rankable": ds.rankable.values.astype(bool),
            "reference max strain": ds.reference_max_strain.values,
            "self-check max dist [mm]": 1e3 * ds.reference_check_distance.values,
            "self-check fitness err [%]": 1e2 * ds.reference_check_fitness_rel.values,
            "self-check station fitness err [%]": 1e2
            * ds.reference_check_station_fitness_rel.values,
        }
    ).to_markdown(index=False, floatfmt=".4g")


def _accuracy_resolution(path: Path) -> str:
    """Fitness error of each resolution K (edges per grid cell, default static setting
    otherwise) against the reference, for the paper's node mean and the station mean, per
    target; with the max node distance, the shape's own error."""
    import pandas as pd
    import xarray as xr

    ds = xr.load_dataset(path)
    runs = [
        int(r) for r in ds.run.values if str(ds.knob.values[r]) in ("default", "nodes_per_cell")
    ]
    runs.sort(key=lambda r: int(ds.nodes_per_cell.values[r]))
    table = pd.DataFrame({"K": [int(ds.nodes_per_cell.values[r]) for r in runs]})
    for target in ds.target.values:
        t = ds.sel(target=target)
        table[f"{target} max dist [mm]"] = 1e3 * t.max_distance.values[runs]
        table[f"{target} node err [%]"] = 1e2 * t.fitness_rel_error.values[runs]
        table[f"{target} station err [%]"] = 1e2 * t.station_fitness_rel_error.values[runs]
    return table.to_markdown(index=False, floatfmt=".3g")


def _summary_runs(path: Path) -> str:
    """Every run of the study, all columns of ``summary.csv``."""
    import pandas as pd

    table = pd.read_csv(path, keep_default_na=False, na_values=[""])
    return table.to_markdown(index=False, floatfmt=".4g")


def _initial_guesses(path: Path) -> str:
    """The area-based initial designs (eqs. 19-20) of the study at search fidelity."""
    import pandas as pd
    import xarray as xr

    rows = []
    for nc in sorted(path.glob("*.nc")):
        ds = xr.load_dataset(nc)
        rows.append(
            {
                "target": ds.attrs["target_name"],
                "rods": 2 * int(ds.attrs["rods_per_direction"]),
                "converged": bool(ds.converged),
                "stable": bool(ds.stable),
                "max strain [%]": 100 * float(ds.max_abs_strain),
                "z_min [mm]": 1e3 * float(ds.z_min),
                "fitness (eq. 22)": float(ds.fitness),
            }
        )
    table = pd.DataFrame(rows).sort_values(["target", "rods"])
    return table.to_markdown(index=False, floatfmt=".4g")


def _search_progress(path: Path) -> str:
    """Per design history: when the search found its first valid design, and its end."""
    import numpy as np
    import pandas as pd
    import xarray as xr

    rows = []
    for nc in sorted(path.glob("*_s*.nc")):
        if nc.stem.endswith("_best"):
            continue
        h = xr.load_dataset(nc)
        valid = np.isfinite(h.fitness.values).any(axis=1)
        first = int(np.argmax(valid)) if valid.any() else None
        rows.append(
            {
                "target": h.attrs["target_name"],
                "rods": int(h.attrs["rods"]),
                "optimizer": h.attrs["optimizer"],
                "seed": int(h.attrs["seed"]),
                "generations": h.sizes["generation"],
                "first valid generation": "none" if first is None else first,
                "simulations until then": "" if first is None else int(h.n_simulations[first]),
                "simulations (search)": int(h.n_simulations[-1]),
                "best (search)": float(h.best_fitness_so_far[-1]),
            }
        )
    return pd.DataFrame(rows).to_markdown(index=False, floatfmt=".4g")


#: (max node distance in m, relative fitness error) pairs: how the choice moves with them.
THRESHOLDS = ((1e-3, 1e-2), (1e-3, 2e-2), (1e-3, 5e-2), (1e-3, float("inf")), (2e-3, 5e-2))


def _accuracy_thresholds(path: Path) -> str:
    """The cheapest setting within other thresholds, on every rankable target, with the
    fitness error of the node mean (the paper's) and of the station mean."""
    import pandas as pd
    import xarray as xr

    from gridshell.studies.accuracy import FITNESS_ERRORS, choose_default

    ds = xr.load_dataset(path)
    rankable = [str(t) for t, r in zip(ds.target.values, ds.rankable.values, strict=True) if r]
    rows = []
    for measure, error in FITNESS_ERRORS.items():
        for distance, rtol in THRESHOLDS:
            run = choose_default(ds, distance, rtol, measure=measure)
            row = {
                "fitness": measure,
                "max dist [mm]": 1e3 * distance,
                "fitness err [%]": 1e2 * rtol,
                "cheapest setting": "none" if run is None else str(ds.label.values[run]),
            }
            for t in rankable:
                sel = ds.sel(target=t)
                for label, var, scale in (
                    ("wall [ms]", "wall_time", 1e3),
                    ("max dist [mm]", "max_distance", 1e3),
                    ("fitness err [%]", error, 1e2),
                ):
                    value = float("nan") if run is None else scale * float(sel[var][run])
                    row[f"{t} {label}"] = value
            rows.append(row)
    return pd.DataFrame(rows).to_markdown(index=False, floatfmt=".4g")


def _pipeline_jobs(path: Path) -> str:
    """Per rule of the study: jobs, summed and longest wall time, summed CPU time (Snakemake
    benchmark files), and the whole run's wall time from the first and last timestamps of
    the newest Snakemake log of the run directory."""
    import pandas as pd

    rows = []
    for tsv in sorted(path.rglob("*.tsv")):
        t = pd.read_csv(tsv, sep="\t")
        rule = str(tsv.parent.relative_to(path))
        rule = f"{rule}/{tsv.stem}" if rule == "studies" else rule  # one job per study
        rows.append({"rule": rule, "s": float(t.s.iloc[0]), "cpu": float(t.cpu_time.iloc[0])})
    jobs = pd.DataFrame(rows)
    table = (
        jobs.groupby("rule")
        .agg(jobs=("s", "size"), wall=("s", "sum"), longest=("s", "max"), cpu=("cpu", "sum"))
        .reset_index()
    )
    table.columns = ["rule (benchmark file)", "jobs", "summed wall [s]", "longest [s]", "CPU [s]"]
    table = table.astype(object)
    logs = sorted((path.parents[1] / ".snakemake" / "log").glob("*.snakemake.log"))
    if logs:
        text = logs[-1].read_text()
        stamps = re.findall(r"^\[(\w{3} \w{3} +\d+ [\d:]+ \d{4})\]$", text, re.MULTILINE)
        start = re.search(r"Date: ([\d-]+ [\d:]+)", text)
        done = re.findall(r"^(\d+) of \d+ steps \(100%\) done$", text, re.MULTILINE)
        if stamps and start and done:
            begin = dt.datetime.strptime(start.group(1), "%Y-%m-%d %H:%M:%S")
            end = dt.datetime.strptime(re.sub(" +", " ", stamps[-1]), "%a %b %d %H:%M:%S %Y")
            table.loc[len(table)] = [
                "whole run incl. jobs without a benchmark file, wall clock (Snakemake log)",
                int(done[-1]),
                (end - begin).total_seconds(),
                None,
                None,
            ]
    return table.to_markdown(index=False, floatfmt=".1f", missingval="")


def _cut_list_rods(path: Path) -> str:
    """The rods table of a design's cut list (``cutlist.md``; lengths and stations in mm)."""
    _, found, rest = path.read_text(encoding="utf-8").partition("## Rods")
    if not found:
        raise ValueError(f"{path}: no '## Rods' section")
    return rest.partition("## Crossings")[0].strip()


SOURCES = {
    "summary": Source("results/tables/summary.md", STUDY),
    "summary_runs": Source("results/tables/summary.csv", STUDY, _summary_runs),
    "summary_seeds": Source("results/tables/summary.md", SEEDS),
    "summary_seeds_runs": Source("results/tables/summary.csv", SEEDS, _summary_runs),
    "table2": Source("results/tables/table2.md", STUDY),
    "joint_methods": Source("results/studies/solvers/solvers.nc", STUDY, _solver_study),
    "accuracy_pareto": Source("results/studies/accuracy/accuracy_pareto.md", STUDY),
    "accuracy_chosen": Source("results/studies/accuracy/accuracy_chosen.md", STUDY),
    "accuracy_cost": Source("results/studies/accuracy/accuracy.nc", STUDY, _accuracy_cost),
    "accuracy_exponents": Source(
        "results/studies/accuracy/accuracy.nc", STUDY, _accuracy_exponents
    ),
    "accuracy_reference": Source(
        "results/studies/accuracy/accuracy.nc", STUDY, _accuracy_reference
    ),
    "accuracy_resolution": Source(
        "results/studies/accuracy/accuracy.nc", STUDY, _accuracy_resolution
    ),
    "accuracy_thresholds": Source(
        "results/studies/accuracy/accuracy.nc", STUDY, _accuracy_thresholds
    ),
    "initial_guesses": Source("results/initial", STUDY, _initial_guesses),
    "search_progress": Source("results/design", STUDY, _search_progress),
    "seeds": Source("results/benchmarks/seeds/seeds.md", "python benchmarks/seeds.py"),
    "pipeline_jobs": Source("results/benchmarks", STUDY, _pipeline_jobs),
    "paper_table2": Source(
        "results/table2/table2.md", "gridshell simulate --paper-table2 --out-dir results/table2"
    ),
    "paper_table2_parametric": Source(
        "results/table2_parametric/table2.md",
        "gridshell simulate --paper-table2 --final-angle parametric "
        "--out-dir results/table2_parametric",
    ),
    "forward": Source("results/benchmarks/forward.md", "python benchmarks/forward.py"),
    "forward_summary": Source(
        "results/benchmarks/forward_summary.md", "python benchmarks/forward.py"
    ),
    **{
        name: Source(f"results/benchmarks/{name}.md", "python benchmarks/forward.py")
        for name in (
            "forward_resolution",
            "forward_reference",
            "forward_scaling",
            "forward_exponents",
        )
    },
    **{
        name: Source(
            f"results/benchmarks/{name}.md",
            "python benchmarks/forward.py --sweep --designs results/reference",
        )
        for name in ("forward_sweep", "forward_sweep_failures", "forward_sweep_distances")
    },
    "full_symmetry": Source(
        "results/benchmarks/full_symmetry.md", "python benchmarks/full_symmetry.py"
    ),
    "equilibria": Source("results/benchmarks/equilibria.md", "python benchmarks/equilibria.py"),
    "stations": Source("results/benchmarks/stations.md", "python benchmarks/stations.py"),
    "sensitivity": Source("results/benchmarks/sensitivity.md", "python benchmarks/sensitivity.py"),
    "optimizers": Source(
        "results/benchmarks/optimizers/optimizers.md", "python benchmarks/optimizers.py"
    ),
    "timber_runs": Source("results/tables/summary.csv", TIMBER, _summary_runs),
    "new_targets": Source("results/tables/summary.csv", NEW_TARGETS, _summary_runs),
    "new_targets_4x": Source("results/tables/summary.csv", NEW_TARGETS_4X, _summary_runs),
    "timber_cutlist_hemisphere": Source(
        "results/build/hemisphere-lath_10_cmaes_s0/cutlist.md", TIMBER, _cut_list_rods
    ),
}

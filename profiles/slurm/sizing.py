"""Job sizes for SLURM from measured job benchmarks.

``collect`` reads a finished run (its ``results/benchmarks/**/*.tsv`` from the rules'
``benchmark:`` directives, and for design jobs the worker count and simulations from the job
log and history) into one CSV of measurements; ``table`` turns the measurements of the default
study and of the smoke study (config/smoke.yaml: two simulation workers per design job) into
the requests of each rule and writes them into README.md here (between ``<!-- sizing -->`` and
``<!-- end sizing -->``). tests/cluster/test_sizing.py checks that the rules' ``resources``
equal these requests.

Requests, per rule, over its measured jobs:

- ``runtime`` [min]: ``RUNTIME_FACTOR`` x (CPU seconds / threads + ``SAMPLING_S``), rounded
  up to 5 min. CPU time, not wall time: a machine shared with other work stretches the wall
  clock, a SLURM allocation does not; ``SAMPLING_S`` covers the benchmark's sampling interval
  (its last CPU sample can be that old).
- ``mem_mb``: ``MEMORY_FACTOR`` x the peak resident memory (all processes of the job), rounded
  up to 250 MB. A design job with ``t`` simulation workers asks ``base + t x per_worker``: base
  from the one-worker design jobs (simulations in the job's own process), per worker from the
  smoke study's two-worker design jobs (see :func:`design_memory`).
- Design jobs of the paper's GA (config/paper.yaml): at most population x (generations + 1)
  simulations, each at the CPU seconds per simulation of that design's job with the most
  simulations in the default study, spread over paper.yaml's threads.

    python profiles/slurm/sizing.py collect RUN_DIR --out measured/default.csv --note "..."
    python profiles/slurm/sizing.py table [--default A.csv ...] [--workers B.csv] [--write]
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

import pandas as pd
import xarray as xr
import yaml

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
README = HERE / "README.md"
MEASURED = HERE / "measured"
# The committed measurements: the default study (files after the first would replace the same
# jobs, as after a config change), and the smoke study (two workers per design job).
DEFAULT_RUNS = (MEASURED / "default.csv",)
WORKERS_RUN = MEASURED / "smoke.csv"
BLOCK = re.compile(r"(<!-- sizing -->\n).*?(<!-- end sizing -->)", re.DOTALL)
RUNTIME_FACTOR = 2.0
MEMORY_FACTOR = 1.5
SAMPLING_S = 30.0
# Benchmark folder -> rule (table2_* files in reference/ are the table2_reference rule).
RULES = {
    "initial": "initial_guess",
    "design": "inverse_design",
    "reference": "reference_simulation",
    "studies/solvers": "solver_study",
    "studies/accuracy": "accuracy_study",
}
WORKERS = re.compile(r"(\d+) worker\(s\)")


def _up(value: float, step: float) -> int:
    return int(step * math.ceil(value / step - 1e-9))


def rule_threads(rules_dir: Path = ROOT / "workflow" / "rules") -> dict[str, str]:
    """``threads:`` of every rule in the rule files (a number, or the name of a function)."""
    text = "\n".join(p.read_text() for p in sorted(rules_dir.glob("*.smk")))
    found = re.findall(r"^rule (\w+):\n(?:(?!^rule ).*\n)*?\s+threads: (\w+)", text, re.MULTILINE)
    return dict(found)


def collect(run: Path) -> pd.DataFrame:
    """One row per benchmarked job of the run in ``run``: rule, job, wall and CPU seconds,
    peak resident memory [MB], threads, and for design jobs the simulations and the search's
    rod edges per grid cell. A resumed design job is left out: its benchmark covers only its
    last session, its simulations all of them."""
    threads = rule_threads(run / "workflow" / "rules")
    rows = []
    for tsv in sorted((run / "results" / "benchmarks").rglob("*.tsv")):
        folder = tsv.parent.relative_to(run / "results" / "benchmarks").as_posix()
        folder = f"{folder}/{tsv.stem}" if folder == "studies" else folder
        rule = "table2_reference" if tsv.stem.startswith("table2_") else RULES[folder]
        bench = pd.read_csv(tsv, sep="\t").iloc[0]
        row = {
            "rule": rule,
            "job": tsv.stem,
            "wall_s": float(bench["s"]),
            "cpu_s": float(bench["cpu_time"]),
            "max_rss_mb": float(bench["max_rss"]),
            "threads": threads[rule],
            "simulations": None,
            "nodes_per_cell": None,
        }
        if rule == "inverse_design":
            log = (run / "results" / "logs" / "design" / f"{tsv.stem}.log").read_text()
            if "resuming from" in log:
                continue
            row["threads"] = WORKERS.search(log).group(1)
            with xr.open_dataset(run / "results" / "design" / f"{tsv.stem}.nc") as ds:
                row["simulations"] = int(ds.n_simulations.values[-1])
                fitness = json.loads(ds.attrs["settings"])["fitness"]
                row["nodes_per_cell"] = fitness["simulation"]["nodes_per_cell"]
        rows.append(row)
    return pd.DataFrame(rows)


def runtime_min(cpu_s: float, threads: int) -> int:
    """Requested run time [min] of a job that needs ``cpu_s`` CPU seconds on ``threads``."""
    return max(5, _up(RUNTIME_FACTOR * (cpu_s / threads + SAMPLING_S) / 60, 5))


def memory_mb(rss_mb: float) -> int:
    return max(250, _up(MEMORY_FACTOR * rss_mb, 250))


def design_memory(default: pd.DataFrame, workers: pd.DataFrame) -> tuple[int, int]:
    """(base, per worker) [MB] of the design jobs' request ``base + threads x per_worker``.

    Base: the largest one-worker design job. A worker process holds its own copy of the
    library and of one simulation, so its memory grows with the grid like the base: per worker
    is the largest one-worker job times the worker's share measured in ``workers`` (a design
    job there with t workers against the same design with one worker here:
    (peak_t - peak_1) / (t x peak_1)).
    """
    designs = pd.concat([default, workers])
    designs = designs[designs.rule == "inverse_design"].astype({"threads": int})
    one = designs[designs.threads == 1].groupby("job").max_rss_mb.max()
    many = designs[(designs.threads > 1) & designs.job.isin(one.index)]
    if one.empty or many.empty:
        raise ValueError("need design jobs with one worker and the same with several workers")
    share = ((many.max_rss_mb - one[many.job].values) / (many.threads * one[many.job].values)).max()
    return memory_mb(one.max()), _up(MEMORY_FACTOR * share * one.max(), 50)


def requests(default: pd.DataFrame, workers: pd.DataFrame) -> pd.DataFrame:
    """Per rule of the default study: jobs, longest wall and CPU time, peak memory, threads and
    the requested runtime and mem_mb (a design job's mem_mb as base + threads x per worker)."""
    base, per_worker = design_memory(default, workers)
    rows = []
    for rule, jobs in default.groupby("rule", sort=True):
        threads = jobs.threads.astype(int)
        need = max(runtime_min(c, t) for c, t in zip(jobs.cpu_s, threads, strict=True))
        mem = (
            f"{base} + {per_worker} x threads"
            if rule == "inverse_design"
            else str(memory_mb(jobs.max_rss_mb.max()))
        )
        rows.append(
            {
                "rule": rule,
                "jobs": len(jobs),
                "threads": "search.threads" if rule == "inverse_design" else str(threads.max()),
                "longest wall [s]": jobs.wall_s.max(),
                "longest CPU [s]": jobs.cpu_s.max(),
                "peak memory [MB]": jobs.max_rss_mb.max(),
                "runtime [min]": need,
                "mem_mb": mem,
            }
        )
    return pd.DataFrame(rows)


def paper_designs(default: pd.DataFrame, workers: pd.DataFrame, paper: dict) -> pd.DataFrame:
    """The paper config's design jobs: per design of the default study (target and rods), CPU
    seconds per simulation of its job with the most simulations (the start-up spread over
    them), the GA's simulation budget, and the requests at paper.yaml's threads."""
    ga, threads = paper["search"]["ga"], int(paper["search"]["threads"])
    budget = ga["population_size"] * (ga["max_generations"] + 1)
    base, per_worker = design_memory(default, workers)
    designs = default[default.rule == "inverse_design"].copy()
    designs["design"] = designs.job.str.replace(r"_(cmaes|ga)_s\d+$", "", regex=True)
    designs["per_sim"] = designs.cpu_s / designs.simulations
    worst = designs.sort_values("simulations").groupby("design").last()
    per_sim = worst.per_sim
    return pd.DataFrame(
        {
            "design (target_rods)": per_sim.index,
            "edges per cell (measured)": worst.nodes_per_cell.astype(int).values,
            "CPU per simulation [s]": per_sim.values,
            "simulations at most": budget,
            "threads": threads,
            "runtime [min]": [runtime_min(budget * s, threads) for s in per_sim.values],
            "mem_mb": base + threads * per_worker,
        }
    )


def render(default: pd.DataFrame, workers: pd.DataFrame, paper: dict, provenance: str) -> str:
    rules = requests(default, workers).to_markdown(index=False, floatfmt=".0f")
    designs = paper_designs(default, workers, paper).to_markdown(index=False, floatfmt=".3g")
    return (
        f"{provenance}\n\n**Default study** (`config/config.yaml`), per rule:\n\n{rules}\n\n"
        f"**Paper's GA** (`config/paper.yaml`), design jobs (the other rules as above):\n\n"
        f"{designs}\n"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    col = sub.add_parser("collect", help="measurements of a finished run into a CSV")
    col.add_argument("run", type=Path, help="the run's working directory")
    col.add_argument("--out", type=Path, required=True)
    col.add_argument("--note", required=True, help="what ran: command, commit, machine, date")
    tab = sub.add_parser("table", help="requests from the measurements (Markdown)")
    tab.add_argument(
        "--default",
        type=Path,
        nargs="+",
        default=list(DEFAULT_RUNS),
        help="CSVs of the default study; a later file's job replaces an earlier one's",
    )
    tab.add_argument("--workers", type=Path, default=WORKERS_RUN, help="CSV of the smoke study")
    tab.add_argument("--write", action="store_true", help=f"rewrite the block in {README}")
    args = parser.parse_args(argv)
    if args.command == "collect":
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(f"# {args.note}\n" + collect(args.run).to_csv(index=False))
        print(f"wrote {args.out}")
        return 0
    text = table_text(args.default, args.workers)
    if args.write:
        README.write_text(BLOCK.sub(lambda m: m[1] + text + m[2], README.read_text()))
        print(f"updated {README}")
    else:
        print(text)
    return 0


def read(*paths: Path) -> pd.DataFrame:
    """The measurements in ``paths``; a job (rule and job name) in a later file replaces the
    same job of an earlier one."""
    jobs = pd.concat([pd.read_csv(p, comment="#", dtype={"threads": str}) for p in paths])
    return jobs.drop_duplicates(["rule", "job"], keep="last").reset_index(drop=True)


def table_text(default_csvs: list[Path], workers_csv: Path) -> str:
    """The README block: provenance (the measurement files' first lines) and both tables."""
    default, workers = read(*default_csvs), read(workers_csv)
    sources = [*default_csvs, workers_csv]
    paper = yaml.safe_load((ROOT / "config" / "paper.yaml").read_text())
    notes = "; ".join(p.read_text().splitlines()[0].lstrip("# ") for p in sources)
    return render(default, workers, paper, f"*Generated by `sizing.py table` from: {notes}.*")


if __name__ == "__main__":
    sys.exit(main())

"""Optimiser benchmark: best fitness against forward simulations and against wall time.

For each target (10 rods, default fitness settings: 4 edges per cell, strain limit 1 %), one run
each of the GA with the paper's settings (Table 1: 500 individuals, up to 150 generations), the
GA with the engineering default (60 individuals), and CMA-ES (2,500 evaluations, step for 10
rods) followed by the least-squares refinement (the star at the end of its curve). Histories go
to ``--out`` and are resumed if the benchmark is interrupted and started again; the figure and
a Markdown table of the final values of every history in ``--out`` are written beside them.

    python benchmarks/optimizers.py [--targets hemisphere semi-ellipsoid] [--workers 2]
                                    [--out results/benchmarks/optimizers] [--plot-only]
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
from pathlib import Path

import pandas as pd
import xarray as xr

from gridshell.optimize.cmaes import CMAESSettings
from gridshell.optimize.ga import GASettings
from gridshell.optimize.outcome import progress_line
from gridshell.optimize.run import run_design
from gridshell.optimize.run_settings import DESIGN_SIGMA0
from gridshell.reporting.figures import optimizer_comparison
from gridshell.surfaces import paper_target

#: label -> (file stem, optimizer, keyword arguments of run_design)
RUNS = {
    "CMA-ES (+ refine)": (
        "cmaes",
        "cmaes",
        {
            "refine": True,
            "cmaes_settings": CMAESSettings(sigma0=DESIGN_SIGMA0, max_evaluations=2500, restarts=2),
        },
    ),
    "GA (default)": ("ga_default", "ga", {"ga_settings": GASettings.default()}),
    "GA (paper)": ("ga_paper", "ga", {"ga_settings": GASettings.paper()}),
}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", nargs="+", default=["hemisphere", "semi-ellipsoid"])
    parser.add_argument("--runs", nargs="+", default=list(RUNS), choices=list(RUNS))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("results/benchmarks/optimizers"))
    parser.add_argument(
        "--plot-only",
        action="store_true",
        help="draw the figure from the histories in --out, run nothing",
    )
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    if not args.plot_only:
        for name in args.targets:
            for label in args.runs:
                stem, optimizer, kwargs = RUNS[label]
                path = args.out / f"{name}_{stem}.nc"
                print(f"== {name}: {label} -> {path}", flush=True)
                run_design(
                    paper_target(name),
                    5,
                    optimizer,
                    args.seed,
                    args.workers,
                    out=path,
                    progress=lambda r: print(progress_line(r), flush=True),
                    **kwargs,
                )
    histories = [
        xr.load_dataset(path).assign_attrs(label=label)
        for name in args.targets
        for label in RUNS
        if (path := args.out / f"{name}_{RUNS[label][0]}.nc").exists()
    ]
    table = pd.DataFrame([summary_row(h) for h in histories])
    (args.out / "optimizers.md").write_text(table.to_markdown(index=False) + "\n")
    print(table.to_markdown(index=False))
    plot(histories, args.out)


def summary_row(history: xr.Dataset) -> dict:
    """One table row from a finished (or interrupted) history: best values, simulations
    (search, refinement and final re-simulation), generations and the search's wall time (s)."""
    finished = "final_fitness" in history
    return {
        "target": history.attrs["target_name"],
        "optimizer": history.attrs["label"],
        "optimizer best": float(history.best_fitness_so_far[-1]),
        "final fitness": float(history.final_fitness) if finished else float("nan"),
        "generations": history.sizes["generation"],
        "simulations": int(history.total_simulations if finished else history.n_simulations[-1]),
        "search wall time [s]": round(float(history.wall_time[-1]), 1),
        "status": history.attrs.get("status", ""),
    }


def plot(histories, out: Path) -> None:
    """Best fitness against simulations and wall time, PNG and PDF in ``out``."""
    for path in optimizer_comparison(
        histories, [out / "optimizers.png", out / "optimizers.pdf"], wall_time=True
    ):
        print("wrote", path)


if __name__ == "__main__":
    main()

"""How much a CMA-ES search depends on its seed: one target, several seeds, the default study's
search settings (10 rods, 4 edges per cell, strain limit 1 %, sigma0 for 10 rods, refinement).

With the defaults (the semi-ellipsoid, 2,500 evaluations, one IPOP restart, three refinement
evaluations, as in config/config.yaml) seed 0 repeats the default study's run. Histories go to
``--out`` (resumed if present); ``seeds.csv`` and ``seeds.md`` are written beside them.

    python benchmarks/seeds.py [--target semi-ellipsoid] [--seeds 0 1 2 3] [--workers 2]
                               [--max-evaluations 2500] [--out results/benchmarks/seeds]
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from gridshell.design.design import paper_reference
from gridshell.optimize.cmaes import CMAESSettings
from gridshell.optimize.refine import RefineSettings
from gridshell.optimize.run import run_design
from gridshell.optimize.run_settings import DESIGN_SIGMA0
from gridshell.surfaces.targets import paper_target


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--target", default="semi-ellipsoid")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--max-evaluations", type=int, default=2500)
    parser.add_argument("--out", type=Path, default=Path("results/benchmarks/seeds"))
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    paper = paper_reference()["reported_fitness"].get(args.target, {}).get("final", np.nan)
    rows = []
    for seed in args.seeds:
        outcome = run_design(
            paper_target(args.target),
            5,
            "cmaes",
            seed,
            args.workers,
            out=args.out / f"{args.target}_cmaes_s{seed}.nc",
            refine=True,
            cmaes_settings=CMAESSettings(
                sigma0=DESIGN_SIGMA0, max_evaluations=args.max_evaluations, restarts=1
            ),
            refine_settings=RefineSettings(max_evaluations=3),
        )
        rows.append(
            {
                "target": args.target,
                "seed": seed,
                "optimizer best": outcome.optimizer_fitness,
                "final fitness": outcome.fitness,
                "paper fitness": float(paper),
                "below the paper": bool(outcome.fitness < float(paper)),
                "simulations": outcome.n_simulations,
                "stopped": outcome.stop_reason,
            }
        )
        print(rows[-1], flush=True)
    table = pd.DataFrame(rows)
    table.to_csv(args.out / "seeds.csv", index=False)
    markdown = table.to_markdown(index=False, floatfmt=".4g")
    (args.out / "seeds.md").write_text(markdown + "\n", encoding="utf-8")
    print(markdown)


if __name__ == "__main__":
    main()

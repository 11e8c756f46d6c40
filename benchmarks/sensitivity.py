"""Cost of one exact gradient (all genes) against one forward solve (one core, after JIT warm-up).

For the Table 2 hemisphere and Gaussian at 4 and 32 edges per cell, with the default simulation
settings: the median wall time of a forward solve (``simulate``, the full continuation), of the
exact sensitivities of its equilibrium to every gene with all outputs
(``equilibrium_sensitivity`` + ``output_gradients``), and, for comparison, of a central-difference
gradient by re-solving from the equilibrium (2 warm-started Newton solves per gene). The three
are timed side by side in each repeat, so the ratios share the machine's load.

    python benchmarks/sensitivity.py [--repeats 7] [--out results/benchmarks]

writes sensitivity.csv and sensitivity.md into --out.
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd

from gridshell.design.design import Design, paper_design
from gridshell.simulation import (
    SimulationSettings,
    equilibrium_sensitivity,
    output_gradients,
    simulate,
)

CASES = [("hemisphere", 4), ("gaussian", 4), ("hemisphere", 32), ("gaussian", 32)]
FD_STEP = 1e-6  # rad or m; the FD column is timed, not checked


def _timed(function, *args):
    """(wall time in s, value) of ``function(*args)``."""
    start = time.perf_counter()
    value = function(*args)
    return time.perf_counter() - start, value


def _gradient(design, settings, result):
    sensitivity = equilibrium_sensitivity(design, settings, result)
    return sensitivity, output_gradients(sensitivity, design.target)


def _central_differences(design, settings, result):
    """The eq. (22) gradient by re-solving at genes +- FD_STEP from ``result``."""
    out = []
    for i in range(len(design.genes)):
        values = []
        for sign in (1, -1):
            genes = design.genes.copy()
            genes[i] += sign * FD_STEP
            moved = simulate(Design(design.target, design.n, genes), settings, warm_start=result)
            values.append(moved.fit.fitness)
        out.append((values[0] - values[1]) / (2 * FD_STEP))
    return np.array(out)


def run(repeats: int) -> pd.DataFrame:
    rows = []
    for name, nodes_per_cell in CASES:
        design = paper_design(name)
        settings = SimulationSettings(nodes_per_cell=nodes_per_cell)
        result = simulate(design, settings)  # warm-up: JIT, caches
        sensitivity, _ = _gradient(design, settings, result)
        _central_differences(design, settings, result)
        times = {"forward": [], "gradient": [], "fd": []}
        for _ in range(repeats):
            t, result = _timed(simulate, design, settings)
            times["forward"].append(t)
            times["gradient"].append(_timed(_gradient, design, settings, result)[0])
            times["fd"].append(_timed(_central_differences, design, settings, result)[0])
        median = {k: float(np.median(v)) for k, v in times.items()}
        rows.append(
            {
                "design": f"Table 2 {name}",
                "edges per cell": nodes_per_cell,
                "genes": len(design.genes),
                "free DOFs": result.n_free,
                "unknowns solved": sensitivity.unknowns.split(" -> ")[-1],
                "forward solve [ms]": 1e3 * median["forward"],
                "exact gradient [ms]": 1e3 * median["gradient"],
                "gradient / forward": median["gradient"] / median["forward"],
                "central differences [ms]": 1e3 * median["fd"],
                "central differences / forward": median["fd"] / median["forward"],
            }
        )
        print(rows[-1], flush=True)
    return pd.DataFrame(rows)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--out", type=Path, default=Path("results/benchmarks"))
    args = parser.parse_args(argv)
    table = run(args.repeats)
    args.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "sensitivity.csv", index=False)
    markdown = table.to_markdown(index=False, floatfmt=".3g")
    (args.out / "sensitivity.md").write_text(markdown + "\n", encoding="utf-8")
    print(markdown)


if __name__ == "__main__":
    main()

"""Mirror-symmetry reduction of the full (twisting) model: CPU time per forward solve of the
timber-lath designs, on all free DOFs and on the unknowns of the reduction, side by side.

For the timber-lath preset (a rectangular section, so the full model) on the Table 2 hemisphere
and Gaussian at each resolution: median CPU time (s, one core, after JIT warm-up) of the plain
static solve with and without the reduction, their ratio, Newton iterations, free DOFs and
unknowns, and the largest node distance (m) and largest difference of the stress components
(Pa) between the two equilibria.

    python benchmarks/full_symmetry.py [--repeats 3] [--resolutions 4 8] [--out results/benchmarks]

writes full_symmetry.csv and full_symmetry.md into --out.
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd

from gridshell.design.design import paper_design
from gridshell.mechanics.presets import rod_section
from gridshell.simulation import SimulationSettings, simulate
from gridshell.solvers.static import StaticSettings

TARGETS = ("hemisphere", "gaussian")


def timed(design, settings: SimulationSettings, repeats: int):
    """(last result, median CPU seconds) of ``repeats`` solves."""
    times = []
    for _ in range(repeats):
        start = time.process_time()
        result = simulate(design, settings)
        times.append(time.process_time() - start)
    return result, float(np.median(times))


def run(repeats: int, resolutions: list[int]) -> pd.DataFrame:
    section = rod_section({"preset": "timber-lath"})
    static = StaticSettings(max_total_iterations=2000)  # as config/timber.yaml
    rows = []
    for name in TARGETS:
        design = paper_design(name)
        for k in resolutions:
            plain, reduced = (
                SimulationSettings(section=section, nodes_per_cell=k, static=static, symmetry=s)
                for s in ("none", "auto")
            )
            simulate(design, reduced)  # JIT warm-up
            full, full_cpu = timed(design, plain, repeats)
            sym, sym_cpu = timed(design, reduced, repeats)
            stress = max(
                float(np.abs(getattr(full.stresses, part) - getattr(sym.stresses, part)).max())
                for part in ("axial", "bending", "shear")
            )
            rows.append(
                {
                    "target": name,
                    "edges per cell": k,
                    "model": full.model,
                    "free DOFs": full.n_free,
                    "reduction": sym.symmetry,
                    "CPU s, all free DOFs": full_cpu,
                    "CPU s, reduced": sym_cpu,
                    "speed-up": full_cpu / sym_cpu,
                    "Newton iterations, all / reduced": f"{full.iterations} / {sym.iterations}",
                    "both converged and stable": full.converged
                    and sym.converged
                    and full.stability.stable
                    and sym.stability.stable,
                    "max node distance (m)": float(np.abs(full.positions - sym.positions).max()),
                    "max stress difference (Pa)": stress,
                }
            )
            print(rows[-1], flush=True)
    return pd.DataFrame(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--resolutions", type=int, nargs="+", default=[4, 8])
    parser.add_argument("--out", type=Path, default=Path("results/benchmarks"))
    args = parser.parse_args()
    table = run(args.repeats, args.resolutions)
    args.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "full_symmetry.csv", index=False)
    (args.out / "full_symmetry.md").write_text(table.to_markdown(index=False, floatfmt=".3g"))


if __name__ == "__main__":
    main()

"""Forward-solve benchmark on the Table 2 hemisphere (one core, after JIT warm-up).

For static vs dynamic, centreline vs full model and nodes_per_cell in {1, 2, 4, 8}: median wall
time per forward solve, Newton iterations, DOFs and the max node distance to a fine, tightly
converged reference (nodes_per_cell = 16, force_rtol = 1e-10). Also the time of one
factorisation + solve of the Hessian at each size, over all free DOFs and over the unknowns of
the symmetry reduction the static solver uses (the floor a Newton iteration cannot beat), and
the speed ratio static/dynamic at equal resolution, measured side by side in this run.

Then the static solver per resolution (:mod:`forward_resolution`): for the four Table 2 designs
and the 26-rod Gaussian initial design at 4-32 edges per cell, plain and nested, the median wall
and CPU time per solve, Newton iterations, Hessian factorisations and assemblies, the share of
the time spent assembling and factorising, and the max node distance and fitness error against
a 48-edges-per-cell reference; the fitted cost exponents at 32 edges per cell over the Gaussian
initial designs with 10-26 rods.

    python benchmarks/forward.py [--repeats 7] [--dynamic-repeats 3] [--resolution-repeats 7]
                                 [--out results/benchmarks]

writes forward.csv, forward.md and forward_summary.md (the speed ratio), forward_resolution.*,
forward_reference.*, forward_scaling.* and forward_exponents.* into --out.

    python benchmarks/forward.py --sweep [--designs DIR ...] [--out results/benchmarks]

runs only the convergence sweep (:mod:`forward_sweep`): every area-based initial design of the
paper targets with 10-26 rods and every simulation dataset in each DIR (a study's
results/reference), at 2-32 edges per cell on the reference path (nested from 4) and plain;
writes forward_sweep_solves.csv (every solve), forward_sweep.* (per design),
forward_sweep_failures.* (every solve not stable on the branch at 4 edges per cell, with its
reason) and forward_sweep_distances.* (the distances to that branch on both sides).
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import time
from pathlib import Path

import forward_sweep
import numpy as np
import pandas as pd
from forward_resolution import resolution_table, scaling_tables, warm_up

from gridshell.design.design import paper_design
from gridshell.mechanics.centreline import CentrelineModel
from gridshell.mechanics.symmetry import symmetric_dofmap, symmetry_group
from gridshell.simulation import SimulationSettings, simulate
from gridshell.simulation.comparison import node_distances
from gridshell.solvers.linalg import factor_symmetric
from gridshell.solvers.objective import Potential

RESOLUTIONS = (1, 2, 4, 8)


def factor_solve_time(
    result, settings: SimulationSettings, reduced: bool, repeats: int = 50
) -> float:
    """Median time (s) of one factorisation + solve of the Hessian at the final equilibrium of
    ``result``: over all free DOFs, or over the unknowns of the symmetry reduction."""
    model = CentrelineModel(result.network, settings.section)
    if reduced:
        model.use_dofmap(
            symmetric_dofmap(result.network, model.free, symmetry_group(result.network))
        )
    q = result.positions.ravel().copy()
    _, grad, assemble = Potential(model, q)(model.dofs.restrict(q), True)
    hessian = assemble()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        lu, _ = factor_symmetric(hessian)
        lu.solve(-grad)
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def run(repeats: int, dynamic_repeats: int) -> pd.DataFrame:
    design = paper_design("hemisphere")
    reference = simulate(design, SimulationSettings(nodes_per_cell=16, force_rtol=1e-10))
    assert reference.converged, reference.reason
    rows = []
    for solver in ("static", "dynamic"):
        for model in ("centreline", "full"):
            for k in RESOLUTIONS:
                settings = SimulationSettings(solver=solver, model=model, nodes_per_cell=k)
                simulate(design, settings)  # JIT warm-up and caches
                results = [
                    simulate(design, settings)
                    for _ in range(repeats if solver == "static" else dynamic_repeats)
                ]
                last = results[-1]
                error = node_distances(
                    last.network, last.positions, reference.network, reference.positions
                )
                rows.append(
                    dict(
                        solver=solver,
                        model=model,
                        nodes_per_cell=k,
                        dofs=last.n_dofs,
                        converged=last.converged,
                        newton_iterations=last.iterations,
                        median_ms=1e3 * np.median([r.wall_time for r in results]),
                        max_error_mm=1e3 * error.max(),
                        rms_error_mm=1e3 * np.sqrt(np.mean(error**2)),
                        fitness=last.fit.fitness,
                        unknowns=len(last.network.free_nodes) * 3
                        if "symmetry" not in last.symmetry
                        else int(last.symmetry.split("-> ")[1].split()[0]),
                        factor_solve_full_ms=1e3 * factor_solve_time(last, settings, False),
                        factor_solve_reduced_ms=1e3 * factor_solve_time(last, settings, True),
                    )
                )
                print(
                    f"{solver:8s} {model:10s} K={k}: {rows[-1]['median_ms']:9.1f} ms, "
                    f"error {rows[-1]['max_error_mm']:.3f} mm",
                    flush=True,
                )
    return pd.DataFrame(rows)


def write(out: Path, name: str, table: pd.DataFrame) -> None:
    """Write ``table`` as ``name``.csv and ``name``.md into ``out`` and print it."""
    table.to_csv(out / f"{name}.csv", index=False)
    markdown = table.to_markdown(index=False, floatfmt=".4g")
    (out / f"{name}.md").write_text(markdown + "\n", encoding="utf-8")
    print(f"\n{name}:\n{markdown}", flush=True)


def sweep(out: Path, directories: list[Path]) -> None:
    """The convergence sweep's tables into ``out``."""
    designs = forward_sweep.initial_designs()
    for directory in directories:
        designs += forward_sweep.study_designs(directory)
    long = forward_sweep.sweep(designs)
    write(out, "forward_sweep", forward_sweep.wide_table(long))
    write(out, "forward_sweep_failures", forward_sweep.failure_table(long))
    write(out, "forward_sweep_distances", forward_sweep.distance_table(long))
    long.to_csv(out / "forward_sweep_solves.csv", index=False)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--dynamic-repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=Path("results/benchmarks"))
    parser.add_argument("--resolution-repeats", type=int, default=7)
    parser.add_argument("--sweep", action="store_true", help="run only the convergence sweep")
    parser.add_argument(
        "--designs",
        type=Path,
        action="append",
        default=[],
        metavar="DIR",
        help="with --sweep: also every simulation dataset (*.nc) in DIR, e.g. results/reference",
    )
    args = parser.parse_args(argv)
    if args.designs and not args.sweep:
        parser.error("--designs needs --sweep")
    args.out.mkdir(parents=True, exist_ok=True)
    if args.sweep:
        return sweep(args.out, args.designs)
    warm_up()
    per_resolution, references = resolution_table(args.resolution_repeats)
    write(args.out, "forward_resolution", per_resolution)
    write(args.out, "forward_reference", references)
    points, exponents = scaling_tables(args.resolution_repeats)
    write(args.out, "forward_scaling", points)
    write(args.out, "forward_exponents", exponents)
    table = run(args.repeats, args.dynamic_repeats)
    write(args.out, "forward", table)
    static = table[(table.solver == "static") & (table.model == "centreline")]
    good = static[static.max_error_mm <= 1.0].sort_values("median_ms").iloc[0]
    dynamic = table[
        (table.solver == "dynamic")
        & (table.model == "centreline")
        & (table.nodes_per_cell == good.nodes_per_cell)
    ].iloc[0]
    summary = pd.DataFrame(
        [
            {
                "setting": "static centreline, cheapest at <= 1 mm",
                "nodes_per_cell": good.nodes_per_cell,
                "median_ms": good.median_ms,
                "max_error_mm": good.max_error_mm,
            },
            {
                "setting": "dynamic centreline (paper protocol), same K",
                "nodes_per_cell": dynamic.nodes_per_cell,
                "median_ms": dynamic.median_ms,
                "max_error_mm": dynamic.max_error_mm,
            },
        ]
    ).assign(speed_ratio=lambda t: dynamic.median_ms / t.median_ms)
    (args.out / "forward_summary.md").write_text(
        summary.to_markdown(index=False, floatfmt=".4g") + "\n", encoding="utf-8"
    )
    print(
        f"\nstatic centreline at <= 1 mm error: K = {good.nodes_per_cell}, "
        f"{good.median_ms:.1f} ms (target <= 20 ms), error {good.max_error_mm:.3f} mm"
    )
    print(
        f"dynamic (paper protocol) at the same K: {dynamic.median_ms:.0f} ms, error "
        f"{dynamic.max_error_mm:.3f} mm -> static is {dynamic.median_ms / good.median_ms:.0f}x "
        "faster (target >= 50x)"
    )


if __name__ == "__main__":
    main()

"""Speed against accuracy of one forward solve on the four Table 2 designs (one core).

Runs the full :class:`gridshell.studies.accuracy.AccuracyStudy` (one-at-a-time sweeps around
the default, a nodes_per_cell x force_rtol grid, a few dynamic and full-model points, the cost
study on the Gaussian for 10-26 rods), writes dataset, figures and tables, and prints the
Pareto points, the chosen default, how the choice moves with the thresholds and the cost
exponents.

    python benchmarks/accuracy.py [--out results/benchmarks/accuracy] [--targets ...]
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import json
from pathlib import Path

from gridshell.reporting.accuracy_plots import write_accuracy_study
from gridshell.studies.accuracy import (
    AccuracyStudy,
    choose_default,
    chosen_table,
    pareto_table,
    run_accuracy_study,
)
from gridshell.surfaces import PAPER_TARGETS

#: (max node distance in m, relative fitness error) pairs to show how the choice moves.
SENSITIVITY = (
    (1e-3, 1e-2),
    (1e-3, 2e-2),
    (1e-3, 5e-2),
    (1e-3, float("inf")),
    (2e-3, 5e-2),
    (0.5e-3, 1e-2),
)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/benchmarks/accuracy"))
    parser.add_argument("--targets", nargs="+", choices=PAPER_TARGETS, default=PAPER_TARGETS)
    args = parser.parse_args(argv)
    ds = run_accuracy_study(AccuracyStudy(targets=tuple(args.targets)))
    paths = write_accuracy_study(ds, args.out)
    md = dict(index=False, floatfmt=".4g")
    print(pareto_table(ds).to_markdown(**md), end="\n\n")
    print(chosen_table(ds).to_markdown(**md), end="\n\n")
    rankable = [str(t) for t, r in zip(ds.target.values, ds.rankable.values, strict=True) if r]
    print(
        f"thresholds: max node distance <= {1e3 * ds.attrs['max_distance_m']:g} mm, fitness "
        f"error <= {100 * ds.attrs['fitness_rtol']:g} %, on the rankable targets {rankable}"
    )
    print(f"chosen default: {ds.attrs['chosen_default']}")
    print("\nchoice against the thresholds (cheapest on all rankable targets):")
    for distance, rtol in SENSITIVITY:
        run = choose_default(ds, distance, rtol)
        what = (
            "none"
            if run is None
            else (
                f"{ds.label.values[run]}: "
                + ", ".join(
                    f"{t} {1e3 * float(ds.wall_time.sel(target=t)[run]):.1f} ms "
                    f"{1e3 * float(ds.max_distance.sel(target=t)[run]):.2f} mm "
                    f"{100 * float(ds.fitness_rel_error.sel(target=t)[run]):.2f} %"
                    for t in rankable
                )
            )
        )
        print(f"  <= {1e3 * distance:g} mm, <= {100 * rtol:g} %: {what}")
    print("\nreference self-check (K = check_nodes_per_cell vs reference):")
    for t in ds.target.values:
        print(
            f"  {t}: {1e3 * float(ds.reference_check_distance.sel(target=t)):.3f} mm, "
            f"fitness {100 * float(ds.reference_check_fitness_rel.sel(target=t)):.2f} %, "
            f"reference strain {float(ds.reference_max_strain.sel(target=t)):.4g}"
        )
    print(f"\ncost of the default static solve, {json.loads(ds.attrs['study'])['scaling_target']}:")
    for i in range(ds.sizes["rods"]):
        print(
            f"  {int(ds.rods[i])} rods: {int(ds.scaling_free_dofs[i])} free DOFs, "
            f"{int(ds.scaling_unknowns[i])} unknowns, "
            f"{1e3 * float(ds.scaling_wall_time[i]):.1f} ms wall, "
            f"{1e3 * float(ds.scaling_cpu_time[i]):.1f} ms CPU, {ds.scaling_reason.values[i]}"
        )
    print(
        f"  time ~ free DOFs^{float(ds.exponent_time_vs_dofs):.2f} "
        f"(CPU: ^{float(ds.exponent_cpu_time_vs_dofs):.2f}), "
        f"time ~ rods^{float(ds.exponent_time_vs_rods):.2f}"
    )
    print(
        f"\ntotal wall time {ds.attrs['total_wall_time_s']:.1f} s, 1-min load average at "
        f"start/end {ds.attrs['load_average_1min_start_end']} on {ds.attrs['cpu_count']} cores"
    )
    for path in paths:
        print(f"wrote {path}")


if __name__ == "__main__":
    main()

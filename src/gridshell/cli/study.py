"""``gridshell study solvers|accuracy``: the joint-method (Fig. 9) and speed-against-error
studies."""

from __future__ import annotations

from gridshell.cli.options import positive_int
from gridshell.reporting.joint_method_plots import write_solver_study
from gridshell.studies.joint_methods import (
    SolverStudy,
    run_solver_study,
    study_table,
)
from gridshell.surfaces import PAPER_TARGETS


def _study_solvers(args) -> int:
    """Paper Fig. 9: run the grid (or its quick subset), write dataset and figure, print."""
    study = SolverStudy.quick(args.workers) if args.quick else SolverStudy(workers=args.workers)
    ds = run_solver_study(study)
    paths = write_solver_study(ds, args.out_dir)
    print(study_table(ds).to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    print(
        f"total wall time: {float(ds.total_wall_time):.1f} s on {study.workers} worker(s); "
        f"CPU time of the runs: {float(ds.total_cpu_time):.1f} s"
    )
    for path in paths:
        print(f"wrote {path}")
    return 0


def _study_accuracy(args) -> int:
    """Speed against accuracy of one forward solve: run, write dataset, figures and tables."""
    from gridshell.reporting.accuracy_plots import write_accuracy_study
    from gridshell.studies.accuracy import (
        AccuracyStudy,
        chosen_table,
        pareto_table,
        run_accuracy_study,
    )

    targets = tuple(args.targets) if args.targets else None
    if args.quick:
        study = AccuracyStudy.quick(targets or ("hemisphere",))
    else:
        study = AccuracyStudy(targets=targets) if targets else AccuracyStudy()
    ds = run_accuracy_study(study)
    paths = write_accuracy_study(ds, args.out)
    for table in (pareto_table(ds), chosen_table(ds)):
        print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"), end="\n\n")
    print(f"chosen default: {ds.attrs['chosen_default']}")
    print(
        f"cost: time ~ free DOFs^{float(ds.exponent_time_vs_dofs):.2f}, "
        f"~ rods^{float(ds.exponent_time_vs_rods):.2f}"
    )
    print(f"total wall time: {ds.attrs['total_wall_time_s']:.1f} s")
    for path in paths:
        print(f"wrote {path}")
    return 0


STUDIES = {"solvers": _study_solvers, "accuracy": _study_accuracy}


def cmd_study(args) -> int:
    """``gridshell study <name>``: run one study of the paper."""
    return STUDIES[args.study](args)


def add_study(subparsers) -> None:
    """Register ``study`` and its studies."""
    p = subparsers.add_parser(
        "study",
        help="reproduce a study of the paper (dataset + figure)",
        description="Studies of the paper, each written as a netCDF dataset and a figure.",
    )
    studies = p.add_subparsers(dest="study", required=True, metavar="study")
    s = studies.add_parser(
        "solvers",
        help="Fig. 9: joint methods, spring stiffness, time step",
        description="Paper Fig. 9: explicit spring, implicit spring and "
        "shared-node joints at k_s = 0.1..100 EI and dt = 1e-3, "
        "1e-2 s, two discretisations; each run correct / wrong / "
        "failed with its wall time.",
    )
    s.add_argument(
        "--out-dir",
        default="results/study_solvers",
        help="folder for solvers.nc, solvers.png, solvers.pdf (default %(default)s)",
    )
    s.add_argument(
        "--quick",
        action="store_true",
        help="a small subset (one k_s, dt = 1e-2 s, coarse grid) for tests",
    )
    s.add_argument(
        "--workers",
        type=positive_int,
        default=SolverStudy.workers,
        help="parallel processes (default %(default)s)",
    )
    a = studies.add_parser(
        "accuracy",
        help="speed against error of one forward solve",
        description="Sweep solver, model, joint, edges per cell, force "
        "tolerance, continuation and time step on the Table 2 "
        "designs; Pareto fronts of wall time against shape and "
        "fitness error, the cheapest setting within the "
        "thresholds, and the cost against the rod count.",
    )
    a.add_argument(
        "--out",
        default="results/study_accuracy",
        help="folder for accuracy.nc, the figures and the tables (default %(default)s)",
    )
    a.add_argument(
        "--quick",
        action="store_true",
        help="coarse sweeps on one target (default hemisphere) for tests",
    )
    a.add_argument(
        "--targets",
        nargs="+",
        choices=PAPER_TARGETS,
        metavar="TARGET",
        help=f"targets to sweep (default: all of {', '.join(PAPER_TARGETS)})",
    )
    p.set_defaults(func=cmd_study)

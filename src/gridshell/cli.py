"""Command line interface: ``gridshell <subcommand> ...``.

Each subcommand has a ``_add_<name>`` function that registers its arguments and a ``cmd_<name>``
function that runs it. Invalid input (a ``ValueError`` from the library or from parsing) ends
the program with a one-line message on stderr and exit code 2, like argparse's own errors.
Results go to stdout; the library's log records go to stderr (warnings, or with ``-v`` the
run events too: start, resume, restarts, stop, refinement, worker pool).

The module is longer than 400 lines because it registers the options of every subcommand, each
``_add_<name>`` beside its ``cmd_<name>``.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import logging
import math
from collections.abc import Iterator
from pathlib import Path

import pandas as pd

from gridshell.design.design import Design, paper_design, paper_reference
from gridshell.design.genes import rods_per_direction
from gridshell.design.initial_guess import initial_genes
from gridshell.design.layout import FINAL_ANGLE_READINGS
from gridshell.io import simulation_dataset, write_dataset
from gridshell.optimize.cmaes import CMAESSettings
from gridshell.optimize.evaluation import FitnessSettings
from gridshell.optimize.ga import GASettings
from gridshell.optimize.history import best_path
from gridshell.optimize.run import (
    OPTIMIZERS,
    default_settings,
    design_summary,
    progress_line,
    run_design,
)
from gridshell.reporting.joint_method_plots import write_solver_study
from gridshell.reporting.summary import flag_text, result_summary
from gridshell.simulation import MODELS, SOLVERS, SimulationSettings, simulate
from gridshell.studies.joint_methods import (
    SolverStudy,
    run_solver_study,
    study_table,
)
from gridshell.surfaces import PAPER_TARGETS, paper_target

DEFAULT_RODS = 10
PROFILES = ("default", "paper")


def _numbers(text: str, option: str) -> tuple[float, ...]:
    """Comma-separated finite numbers, e.g. ``"0.78,0.74"``; ValueError naming a bad item."""
    values = []
    for item in text.split(","):
        try:
            value = float(item)
        except ValueError:
            raise ValueError(f"{option}: {item.strip()!r} is not a number") from None
        if not math.isfinite(value):
            raise ValueError(f"{option}: {item.strip()!r} is not a finite number")
        values.append(value)
    return tuple(values)


def _positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}")
    return value


def _settings(args) -> SimulationSettings:
    """Simulation settings from the command line options."""
    snapshots = _numbers(args.snapshots, "--snapshots") if args.snapshots is not None else ()
    return SimulationSettings(
        solver=args.solver,
        model=args.model,
        nodes_per_cell=args.nodes_per_cell,
        snapshots=snapshots,
        smallest_eigenvalue=args.eigenvalue,
    )


def _design(args) -> Design:
    """Design from --target, --rods and --genes (area-based initial guess without --genes)."""
    target = paper_target(args.target)
    n = rods_per_direction(DEFAULT_RODS if args.rods is None else args.rods)
    genes = (
        _numbers(args.genes, "--genes")
        if args.genes is not None
        else initial_genes(target, n, args.final_angle)
    )
    return Design(target, n, genes, args.final_angle)


def _table2_row(ds, paper_fitness: float) -> dict:
    """One line of the Table 2 comparison from a simulation dataset (distances in mm)."""
    return {
        "target": ds.attrs["target_name"],
        "converged": flag_text(ds, "converged"),
        "stable": flag_text(ds, "stable"),
        "z_min [m]": float(ds.z_min),
        "max strain": float(ds.max_abs_strain),
        "fitness (text R_eq)": float(ds.fitness),
        "fitness (printed R_eq)": float(ds.fitness_printed_req),
        "paper fitness": paper_fitness,
        "mean dist [mm]": 1e3 * float(ds.mean_distance),
        "max dist [mm]": 1e3 * float(ds.max_distance),
        "reach. worst ratio": float(ds.reachability_worst_ratio),
        "wall time [s]": float(ds.wall_time),
    }


def _paper_table2(args, settings: SimulationSettings) -> int:
    """Simulate the four Table 2 designs, print the comparison, optionally write each one."""
    reported = paper_reference()["reported_fitness"]
    out_dir = Path(args.out_dir) if args.out_dir else None
    if out_dir:
        out_dir.mkdir(parents=True, exist_ok=True)
    rows = []
    for name in PAPER_TARGETS:
        design = paper_design(name, args.final_angle)
        ds = simulation_dataset(simulate(design, settings), design, settings)
        rows.append(_table2_row(ds, float(reported[name]["final"])))
        if out_dir:
            write_dataset(ds, out_dir / f"{name}.nc")
    table = pd.DataFrame(rows)
    print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    if out_dir:
        (out_dir / "table2.md").write_text(
            table.to_markdown(index=False, floatfmt=".4g") + "\n", encoding="utf-8"
        )
        print(f"wrote {len(rows)} datasets and table2.md to {out_dir}")
    return 0


def _check_simulate(args) -> None:
    """Options that only make sense for a single design or only for --paper-table2."""
    single = {"--rods": args.rods, "--genes": args.genes, "--out": args.out}
    if args.paper_table2:
        given = [name for name, value in single.items() if value is not None]
        if given:
            raise ValueError(f"{', '.join(given)} cannot be combined with --paper-table2")
    elif args.out_dir:
        raise ValueError("--out-dir needs --paper-table2 (use --out for one design)")
    if args.out and not Path(args.out).parent.is_dir():
        raise ValueError(f"--out: folder {str(Path(args.out).parent)!r} does not exist")


def cmd_simulate(args) -> int:
    """``gridshell simulate``: one design (or the four Table 2 designs)."""
    _check_simulate(args)
    settings = _settings(args)
    if args.imperfections is not None and (args.paper_table2 or args.imperfections < 0):
        raise ValueError(
            "--imperfections: needs one design (not --paper-table2) and a count "
            f">= 0, got {args.imperfections}"
        )
    if args.seed is not None and args.imperfections is None:
        raise ValueError("--seed needs --imperfections")
    if args.paper_table2:
        return _paper_table2(args, settings)
    design = _design(args)
    search = None
    if args.imperfections is None:
        result = simulate(design, settings)
    else:  # the default run, then re-runs under other imperfections
        from gridshell.simulation.equilibria import find_equilibria

        search = find_equilibria(design, settings, args.imperfections, args.seed or 0)
        result = search.default
    ds = simulation_dataset(result, design, settings)
    if search is not None:
        from gridshell.io import to_json

        ds.attrs["equilibria"] = to_json(search.records())
    written = write_dataset(ds, args.out) if args.out else None
    print(result_summary(ds))
    if search is not None:
        print(search.summary())
    if written:
        print(f"wrote {written}")
    return 0


def _add_simulate(subparsers) -> None:
    """Register ``simulate`` and its options."""
    p = subparsers.add_parser(
        "simulate",
        help="buckle a design and measure it",
        description="Forward simulation of a gridshell design.",
    )
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--target", help=f"paper target: {', '.join(PAPER_TARGETS)}")
    what.add_argument(
        "--paper-table2",
        action="store_true",
        help="simulate the four optimal designs of the paper's Table 2",
    )
    p.add_argument(
        "--rods",
        type=int,
        help=f"total rod count 2n with n odd >= 5: 10, 14, 18, ... (default {DEFAULT_RODS})",
    )
    p.add_argument(
        "--genes",
        help="comma-separated chromosome (m and rad; write --genes=-0.1,.. "
        "for a leading minus); default: area-based initial guess",
    )
    p.add_argument("--out", help="netCDF file for the result dataset")
    p.add_argument(
        "--out-dir", help="with --paper-table2: folder for one netCDF per design and table2.md"
    )
    p.add_argument("--solver", choices=SOLVERS, default=SimulationSettings.solver)
    p.add_argument("--model", choices=MODELS, default=SimulationSettings.model)
    p.add_argument(
        "--nodes-per-cell",
        type=_positive_int,
        default=SimulationSettings.nodes_per_cell,
        metavar="K",
        help="edges per grid cell (default %(default)s)",
    )
    p.add_argument(
        "--final-angle",
        choices=FINAL_ANGLE_READINGS,
        default=FINAL_ANGLE_READINGS[0],
        help="reading of the final angles on an elliptic boundary",
    )
    p.add_argument(
        "--snapshots",
        help="comma-separated actuation parameters (static: lambda "
        "in [0, 1]; dynamic: time in s) to record",
    )
    p.add_argument(
        "--eigenvalue",
        action="store_true",
        help="also compute the smallest Hessian eigenvalue (N/m)",
    )
    p.add_argument(
        "--imperfections",
        type=int,
        metavar="K",
        help="also re-run the buckling with the bias reversed and off and K seeded "
        "random imperfections; print the distinct stable equilibria",
    )
    p.add_argument(
        "--seed",
        type=int,
        metavar="S",
        help="with --imperfections: seed of the random imperfections (default 0)",
    )
    p.set_defaults(func=cmd_simulate)


def _override(settings, changes: dict):
    """``settings`` with the options actually given (not None) replaced."""
    return dataclasses.replace(settings, **{k: v for k, v in changes.items() if v is not None})


def _search_settings(args) -> tuple[GASettings | None, CMAESSettings | None]:
    """GA or CMA-ES settings from --profile and the budget options."""
    if args.optimizer == "ga":
        if args.max_evaluations is not None:
            raise ValueError(
                "--max-evaluations applies to --optimizer cmaes; the GA's budget is "
                "--max-generations"
            )
        base = GASettings.paper() if args.profile == "paper" else default_settings("ga")
        changes = {"population_size": args.population, "max_generations": args.max_generations}
        return _override(base, changes), None
    if args.profile == "paper":
        raise ValueError("--profile paper is the paper's GA (Table 1); use it with --optimizer ga")
    if args.max_generations is not None:
        raise ValueError(
            "--max-generations applies to --optimizer ga; the CMA-ES budget is --max-evaluations"
        )
    changes = {"population_size": args.population, "max_evaluations": args.max_evaluations}
    return None, _override(default_settings("cmaes"), changes)


def cmd_design(args) -> int:
    """``gridshell design``: inverse design of a paper target, resumable."""
    if not Path(args.out).parent.is_dir():
        raise ValueError(f"--out: folder {str(Path(args.out).parent)!r} does not exist")
    target = paper_target(args.target)
    n = rods_per_direction(args.rods)
    ga_settings, cmaes_settings = _search_settings(args)
    fitness = FitnessSettings(
        strain_limit=args.strain_limit,
        shape_penalty_weight=args.shape_penalty_weight,
        simulation=SimulationSettings(nodes_per_cell=args.nodes_per_cell),
    )
    outcome = run_design(
        target,
        n,
        args.optimizer,
        seed=args.seed,
        workers=args.workers,
        out=Path(args.out),
        refine=args.refine,
        ga_settings=ga_settings,
        cmaes_settings=cmaes_settings,
        fitness_settings=fitness,
        progress=lambda report: print(progress_line(report), flush=True),
        overwrite=args.overwrite,
    )
    print("\n".join(design_summary(outcome)))
    return 0


def _add_design(subparsers) -> None:
    """Register ``design`` and its options."""
    p = subparsers.add_parser(
        "design",
        help="find the genes whose gridshell best matches a target",
        description="Inverse design (paper section 4): GA or CMA-ES on the Fig. 8 fitness, "
        "optional least-squares refinement. Re-running with the same options "
        "resumes an interrupted run from its history file.",
    )
    p.add_argument("--target", required=True, help=f"paper target: {', '.join(PAPER_TARGETS)}")
    p.add_argument(
        "--rods",
        type=int,
        default=DEFAULT_RODS,
        help="total rod count 2n with n odd >= 5: 10, 14, 18, ... (default %(default)s)",
    )
    p.add_argument("--optimizer", choices=tuple(OPTIMIZERS), default="ga")
    p.add_argument(
        "--profile",
        choices=PROFILES,
        default="default",
        help="GA settings: 'paper' (Table 1: 500 individuals, <= 150 generations) or "
        "'default' (60 individuals, <= 100 generations)",
    )
    p.add_argument(
        "--population",
        type=_positive_int,
        metavar="N",
        help="population size (overrides the profile; CMA-ES: first run's)",
    )
    p.add_argument(
        "--max-generations",
        type=_positive_int,
        metavar="G",
        help="GA: stop after generation G (overrides the profile)",
    )
    p.add_argument(
        "--max-evaluations",
        type=_positive_int,
        metavar="E",
        help=f"CMA-ES: fitness evaluations over all restarts "
        f"(default {CMAESSettings.max_evaluations})",
    )
    p.add_argument(
        "--refine",
        action="store_true",
        help="refine the best design by least squares on node-to-surface distances",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (default %(default)s)")
    p.add_argument(
        "--workers",
        type=_positive_int,
        default=1,
        help="processes for the simulations (default %(default)s)",
    )
    p.add_argument(
        "--strain-limit",
        type=float,
        default=FitnessSettings.strain_limit,
        help="largest admissible axial strain (default %(default)s)",
    )
    p.add_argument(
        "--shape-penalty-weight",
        type=float,
        metavar="W",
        default=FitnessSettings.shape_penalty_weight,
        help="CMA-ES: a shape over the strain limit or below the ground scores "
        "eq. (22) + W * excess (default %(default)s)",
    )
    p.add_argument(
        "--nodes-per-cell",
        type=_positive_int,
        default=SimulationSettings.nodes_per_cell,
        metavar="K",
        help="edges per grid cell (default %(default)s)",
    )
    p.add_argument(
        "--out",
        required=True,
        help=f"history netCDF file (the final design's simulation goes to {best_path('OUT.nc')})",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an existing history instead of resuming it",
    )
    p.set_defaults(func=cmd_design)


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


def _add_study(subparsers) -> None:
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
        type=_positive_int,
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


def build_parser() -> argparse.ArgumentParser:
    """The ``gridshell`` parser with one subparser per subcommand."""
    parser = argparse.ArgumentParser(
        prog="gridshell", description="Inverse design of elastic gridshells."
    )
    parser.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="log the library's run events (start, resume, restarts, stop, refinement, "
        "worker pool) to stderr; without it only warnings are logged",
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="command")
    _add_simulate(subparsers)
    _add_design(subparsers)
    _add_study(subparsers)
    return parser


def main(argv=None) -> int:
    """Run the command line ``argv`` (default: ``sys.argv[1:]``); returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    with _log_to_stderr(args.verbose):
        try:
            return args.func(args)
        except ValueError as exc:
            parser.exit(2, f"{parser.prog} {args.command}: error: {exc}\n")


@contextlib.contextmanager
def _log_to_stderr(verbose: bool) -> Iterator[None]:
    """While the block runs, log records go to stderr: gridshell's from INFO with ``verbose``,
    else from WARNING; other libraries' from WARNING (the root logger's default level)."""
    handler = logging.StreamHandler()
    handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
    package = logging.getLogger("gridshell")
    previous = package.level
    logging.getLogger().addHandler(handler)
    package.setLevel(logging.INFO if verbose else logging.WARNING)
    try:
        yield
    finally:
        logging.getLogger().removeHandler(handler)
        package.setLevel(previous)

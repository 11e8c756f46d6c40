"""``gridshell design``: one inverse design (GA or CMA-ES), resumable from its history."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from gridshell.cli.options import (
    DEFAULT_RODS,
    add_iteration_budget,
    add_nodes_per_cell,
    add_rod_options,
    add_target_options,
    non_negative_int,
    positive_int,
    rod_from_args,
    target_from_args,
)
from gridshell.design.genes import rods_per_direction
from gridshell.optimize.cmaes import CMAESSettings
from gridshell.optimize.evaluation import FitnessSettings
from gridshell.optimize.ga import GASettings
from gridshell.optimize.history import best_path
from gridshell.optimize.outcome import design_summary, progress_line
from gridshell.optimize.run import run_design
from gridshell.optimize.run_settings import OPTIMIZERS, default_settings
from gridshell.simulation import SimulationSettings
from gridshell.solvers.static import StaticSettings

PROFILES = ("default", "paper")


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
    """``gridshell design``: inverse design of a paper or file target, resumable."""
    if not Path(args.out).parent.is_dir():
        raise ValueError(f"--out: folder {str(Path(args.out).parent)!r} does not exist")
    target = target_from_args(args)
    n = rods_per_direction(args.rods)
    ga_settings, cmaes_settings = _search_settings(args)
    fitness = FitnessSettings(
        strain_limit=args.strain_limit,
        shape_penalty_weight=args.shape_penalty_weight,
        utilisation_limit=args.utilisation_limit,
        simulation=SimulationSettings(
            nodes_per_cell=args.nodes_per_cell,
            section=rod_from_args(args),
            static=StaticSettings(max_total_iterations=args.max_total_iterations),
        ),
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
        local_start_iterations=args.local_start,
    )
    print("\n".join(design_summary(outcome)))
    return 0


def add_design(subparsers) -> None:
    """Register ``design`` and its options."""
    p = subparsers.add_parser(
        "design",
        help="find the genes whose gridshell best matches a target",
        description="Inverse design (paper section 4): GA or CMA-ES on the Fig. 8 fitness, "
        "optional least-squares refinement. Re-running with the same options "
        "resumes an interrupted run from its history file.",
    )
    add_target_options(p.add_mutually_exclusive_group(required=True))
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
        type=positive_int,
        metavar="N",
        help="population size (overrides the profile; CMA-ES: first run's)",
    )
    p.add_argument(
        "--max-generations",
        type=positive_int,
        metavar="G",
        help="GA: stop after generation G (overrides the profile)",
    )
    p.add_argument(
        "--max-evaluations",
        type=positive_int,
        metavar="E",
        help=f"CMA-ES: fitness evaluations over all restarts "
        f"(default {CMAESSettings.max_evaluations})",
    )
    p.add_argument(
        "--refine",
        action="store_true",
        help="refine the best design by least squares on node-to-surface distances",
    )
    p.add_argument(
        "--local-start",
        type=non_negative_int,
        metavar="N",
        default=0,
        help="SLSQP iterations at the search resolution from the start chromosome before the "
        "search, whose first generation scores the best design found (default %(default)s: "
        "none; the pipeline's default config runs 40)",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (default %(default)s)")
    p.add_argument(
        "--workers",
        type=positive_int,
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
        help="CMA-ES: a shape over the strain limit, below the ground or with a rod loop scores "
        "eq. (22) + W * excess (default %(default)s)",
    )
    p.add_argument(
        "--utilisation-limit",
        type=float,
        metavar="U",
        help="largest admissible rod utilisation (1: the design strength; default: not "
        "checked; needs a rod with design strengths, e.g. --rod timber-lath)",
    )
    add_nodes_per_cell(p)
    add_rod_options(p)
    add_iteration_budget(p)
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

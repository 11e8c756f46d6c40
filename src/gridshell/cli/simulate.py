"""``gridshell simulate``: one forward simulation (or the paper's Table 2 designs), printed and
optionally written as a result dataset."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from gridshell.cli.options import (
    DEFAULT_RODS,
    add_iteration_budget,
    add_nodes_per_cell,
    add_rod_options,
    add_target_options,
    numbers,
    rod_from_args,
    target_from_args,
)
from gridshell.design.design import Design, paper_design, paper_reference
from gridshell.design.genes import rods_per_direction
from gridshell.design.initial_guess import initial_genes
from gridshell.design.layout import FINAL_ANGLE_READINGS
from gridshell.io import simulation_dataset, write_dataset
from gridshell.reporting.summary import flag_text, result_summary
from gridshell.simulation import MODELS, SOLVERS, SimulationSettings, simulate
from gridshell.solvers.static import StaticSettings
from gridshell.surfaces import PAPER_TARGETS


def _settings(args) -> SimulationSettings:
    """Simulation settings from the command line options."""
    snapshots = numbers(args.snapshots, "--snapshots") if args.snapshots is not None else ()
    return SimulationSettings(
        solver=args.solver,
        model=args.model,
        nodes_per_cell=args.nodes_per_cell,
        snapshots=snapshots,
        smallest_eigenvalue=args.eigenvalue,
        section=rod_from_args(args),
        static=StaticSettings(max_total_iterations=args.max_total_iterations),
    )


def _design(args) -> Design:
    """Design from --target or --target-file, --rods and --genes (area-based initial guess
    without --genes)."""
    target = target_from_args(args)
    n = rods_per_direction(DEFAULT_RODS if args.rods is None else args.rods)
    genes = (
        numbers(args.genes, "--genes")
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


def add_simulate(subparsers) -> None:
    """Register ``simulate`` and its options."""
    p = subparsers.add_parser(
        "simulate",
        help="buckle a design and measure it",
        description="Forward simulation of a gridshell design.",
    )
    what = p.add_mutually_exclusive_group(required=True)
    add_target_options(what)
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
    add_nodes_per_cell(p)
    add_rod_options(p)
    add_iteration_budget(p)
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

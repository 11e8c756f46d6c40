"""``gridshell cutlist | export | view``: the files to build a design from, read from a result
dataset (``gridshell simulate --out``, or ``results/reference/*.nc`` of the pipeline)."""

from __future__ import annotations

from pathlib import Path

from gridshell.build import FORMATS, cut_list, export, write_cut_list
from gridshell.io import read_dataset
from gridshell.reporting.viewer import write_viewer


def _read(path: str):
    """The dataset at ``path``; ValueError naming the file when it is missing or unreadable."""
    if not Path(path).is_file():
        raise ValueError(f"{path}: no such file")
    try:
        return read_dataset(path)
    except OSError as exc:
        raise ValueError(f"{path}: not a readable netCDF dataset ({exc})") from None


def cmd_cutlist(args) -> int:
    """Print the cut list (Markdown), or write its CSV and Markdown files into ``--out``."""
    cut = cut_list(_read(args.result), args.result)
    if args.out is None:
        print(cut.markdown())
        return 0
    for path in write_cut_list(cut, args.out):
        print(f"wrote {path}")
    return 0


def cmd_export(args) -> int:
    """Write the result in one export format."""
    for path in export(_read(args.result), args.result, args.to, args.out):
        print(f"wrote {path}")
    return 0


def cmd_view(args) -> int:
    """Write the interactive HTML viewer."""
    out = Path(args.result).with_suffix(".html") if args.out is None else Path(args.out)
    print(f"wrote {write_viewer(_read(args.result), out, args.result)}")
    return 0


def _result_command(subparsers, name: str, func, summary: str, description: str):
    """A subcommand that reads one result dataset (positional ``result``)."""
    p = subparsers.add_parser(name, help=summary, description=description)
    p.add_argument("result", help="result dataset (netCDF)")
    p.set_defaults(func=func)
    return p


def add_build(subparsers) -> None:
    """Register ``cutlist``, ``export`` and ``view``."""
    p = _result_command(
        subparsers,
        "cutlist",
        cmd_cutlist,
        "cut list of a design (rods, crossing stations, ends)",
        "Cut list of a simulated design: per rod its flat length, crossing stations from its "
        "start end, its ends in the footprint and on the boundary, section and material; per "
        "crossing its rods, stations and deployed position. Refused for a result that did "
        "not converge.",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        help="folder for cutlist_rods.csv, cutlist_crossings.csv and cutlist.md "
        "(default: print the Markdown)",
    )
    p = _result_command(
        subparsers,
        "export",
        cmd_export,
        "export a design to Rhino, OBJ, JSON or ParaView",
        "Export a simulated design (docs/build.md describes the formats). Refused, writing "
        "nothing, for a result that did not converge.",
    )
    p.add_argument("--to", required=True, choices=FORMATS, help="file format")
    p.add_argument(
        "--out",
        metavar="FILE",
        help="output file (default: RESULT with the format's suffix); vtu also writes "
        "FILE.pvd and FILE_snapshots/ beside it",
    )
    p = _result_command(
        subparsers,
        "view",
        cmd_view,
        "interactive 3D viewer (one self-contained HTML file)",
        "Write a self-contained HTML page: the deployed shell coloured by utilisation (or "
        "distance to the target) over the target, the flat footprint, and a slider through "
        "the buckling snapshots.",
    )
    p.add_argument("--out", metavar="FILE", help="HTML file (default: RESULT.html)")

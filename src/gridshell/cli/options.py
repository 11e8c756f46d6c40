"""Option parsers shared by the subcommands: number lists, positive integers, rod count, the
target (paper or file) and the rod's material and section."""

from __future__ import annotations

import argparse
import math

from gridshell.mechanics.presets import PRESETS, rod_section
from gridshell.mechanics.section import Section
from gridshell.simulation import SimulationSettings
from gridshell.solvers.static import StaticSettings
from gridshell.surfaces import PAPER_TARGETS, Target, paper_target, target_from_file

DEFAULT_RODS = 10


def numbers(text: str, option: str) -> tuple[float, ...]:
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


def _integer_at_least(text: str, least: int) -> int:
    try:
        value = int(text)
    except ValueError:
        value = least - 1
    if value < least:
        raise argparse.ArgumentTypeError(f"must be an integer >= {least}, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    return _integer_at_least(text, 1)


def non_negative_int(text: str) -> int:
    """argparse type: an integer >= 0."""
    return _integer_at_least(text, 0)


def add_nodes_per_cell(parser: argparse.ArgumentParser) -> None:
    """The ``--nodes-per-cell K`` option: edges per grid cell of the simulated network."""
    parser.add_argument(
        "--nodes-per-cell",
        type=positive_int,
        default=SimulationSettings.nodes_per_cell,
        metavar="K",
        help="edges per grid cell (default %(default)s)",
    )


def add_target_options(group) -> None:
    """``--target NAME`` (a paper target) and ``--target-file FILE`` (a ``surface`` mapping as
    in the config), in a mutually exclusive ``group``."""
    group.add_argument("--target", help=f"paper target: {', '.join(PAPER_TARGETS)}")
    group.add_argument(
        "--target-file",
        metavar="FILE",
        help="YAML or JSON file with a 'surface' mapping as targets.<name>.surface in the "
        "config (a paper kind with overrides, or formula, a, b) and an optional 'name'",
    )


def target_from_args(args) -> Target:
    """The target of ``--target`` or ``--target-file``."""
    if args.target_file is not None:
        return target_from_file(args.target_file)
    return paper_target(args.target)


def add_rod_options(parser: argparse.ArgumentParser) -> None:
    """``--rod PRESET`` and ``--rod-set KEY=VALUE,...``: the material and section of the rods
    (as the config's search.fitness.rod)."""
    parser.add_argument(
        "--rod",
        choices=tuple(PRESETS),
        help="rod preset (default: the paper's rod; see gridshell.mechanics.presets)",
    )
    parser.add_argument(
        "--rod-set",
        metavar="KEY=VALUE,...",
        help="section fields over the preset, m and Pa, e.g. "
        "shape=rectangle,width=0.0012,height=0.0006",
    )


def rod_from_args(args) -> Section:
    """The rod of ``--rod`` and ``--rod-set`` (ValueError naming a bad key or value)."""
    spec = {} if args.rod is None else {"preset": args.rod}
    for item in (args.rod_set or "").split(","):
        if not item.strip():
            continue
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not key:
            raise ValueError(f"--rod-set: {item.strip()!r} is not KEY=VALUE")
        if key == "shape":
            spec[key] = value
            continue
        try:
            spec[key] = float(value)
        except ValueError:
            raise ValueError(f"--rod-set: {key}={value!r} is not a number") from None
    try:
        return rod_section(spec)
    except ValueError as exc:
        raise ValueError(f"--rod: {exc}") from None


def add_iteration_budget(parser: argparse.ArgumentParser) -> None:
    """``--max-total-iterations N``: Newton iterations a static solve may take in all."""
    parser.add_argument(
        "--max-total-iterations",
        type=positive_int,
        default=StaticSettings.max_total_iterations,
        metavar="N",
        help="Newton iterations a static solve may take in all (default %(default)s; thin "
        "sections in the full model need about 1000)",
    )

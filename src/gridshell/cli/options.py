"""Option parsers shared by the subcommands: number lists, positive integers, rod count."""

from __future__ import annotations

import argparse
import math

from gridshell.simulation import SimulationSettings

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


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}")
    return value


def add_nodes_per_cell(parser: argparse.ArgumentParser) -> None:
    """The ``--nodes-per-cell K`` option: edges per grid cell of the simulated network."""
    parser.add_argument(
        "--nodes-per-cell",
        type=positive_int,
        default=SimulationSettings.nodes_per_cell,
        metavar="K",
        help="edges per grid cell (default %(default)s)",
    )

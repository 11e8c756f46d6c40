"""Command line interface: ``gridshell <subcommand> ...``.

Each subcommand has a module (:mod:`.simulate`, :mod:`.design`, :mod:`.study`, and
:mod:`.build` for ``cutlist``, ``export`` and ``view``) with an
``add_<name>`` function that registers its arguments and a ``cmd_<name>`` function that runs
it. Invalid input (a ``ValueError`` from the library or from parsing) ends
the program with a one-line message on stderr and exit code 2, like argparse's own errors.
Results go to stdout; the library's log records go to stderr (warnings, or with ``-v`` the
run events too: start, resume, restarts, stop, refinement, worker pool).
"""

from __future__ import annotations

import argparse
import contextlib
import logging
from collections.abc import Iterator

from gridshell.cli.build import add_build
from gridshell.cli.design import add_design
from gridshell.cli.simulate import add_simulate
from gridshell.cli.study import add_study

__all__ = ["build_parser", "main"]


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
    add_simulate(subparsers)
    add_design(subparsers)
    add_study(subparsers)
    add_build(subparsers)
    return parser


def main(argv=None) -> int:
    """Run the command line ``argv`` (default: ``sys.argv[1:]``); returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    with log_to_stderr(args.verbose):
        try:
            return args.func(args)
        except ValueError as exc:
            parser.exit(2, f"{parser.prog} {args.command}: error: {exc}\n")


@contextlib.contextmanager
def log_to_stderr(verbose: bool) -> Iterator[None]:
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

"""Logging of pipeline jobs: everything a job reports goes to its Snakemake ``log:`` file."""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Iterator

FORMAT = "%(asctime)s %(levelname)s %(name)s: %(message)s"


@contextlib.contextmanager
def job_log(path, level: int = logging.INFO) -> Iterator[logging.Logger]:
    """Send the records of every logger (``level`` and above) and whatever libraries print to
    stdout or stderr to the file ``path`` while the block runs; yields the job's own logger.

    The handler is attached to the root logger for the block only, so a job script stays a
    thin caller: the library's module loggers report, the script decides where to.
    """
    with (
        open(path, "w") as stream,
        contextlib.redirect_stdout(stream),
        contextlib.redirect_stderr(stream),
    ):
        handler = logging.StreamHandler(stream)
        handler.setFormatter(logging.Formatter(FORMAT))
        root = logging.getLogger()
        previous = root.level
        root.addHandler(handler)
        root.setLevel(level)
        try:
            yield logging.getLogger("gridshell.pipeline.job")
        finally:
            root.removeHandler(handler)
            root.setLevel(previous)

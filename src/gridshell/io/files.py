"""All-or-nothing file writing: every file goes to a temporary name in its folder first and is
renamed only when all of them were written, so a failed export leaves no partial set."""

from __future__ import annotations

import os
import uuid
from collections.abc import Callable, Mapping
from pathlib import Path


def write_atomically(writers: Mapping[Path, Callable[[Path], object]]) -> list[Path]:
    """Call ``writer(tmp)`` for every ``path: writer`` (folders created as needed), then
    rename every temporary file onto its path; on any error remove the temporary files."""
    temps = {}
    try:
        for path, writer in writers.items():
            path = Path(path)
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
            temps[path] = tmp
            writer(tmp)
            if not tmp.exists():
                raise OSError(f"writing {path} produced no file")
        for path, tmp in temps.items():
            os.replace(tmp, path)
    finally:
        for tmp in temps.values():
            tmp.unlink(missing_ok=True)
    return list(temps)

"""One entry point for every export format: ``export(dataset, source, fmt, out)``."""

from __future__ import annotations

from pathlib import Path

import xarray as xr

from gridshell.build.model import build_model
from gridshell.build.plain import write_json, write_obj
from gridshell.build.rhino import write_3dm
from gridshell.build.vtu import write_vtu

WRITERS = {"3dm": write_3dm, "obj": write_obj, "json": write_json, "vtu": write_vtu}
FORMATS = tuple(WRITERS)


def export(ds: xr.Dataset, source, fmt: str, out=None) -> list[Path]:
    """Write ``ds`` (read from file ``source``) in format ``fmt`` (one of :data:`FORMATS`) to
    ``out`` (default: ``source`` with the format's suffix); returns the files written.

    Raises ValueError for an unknown format and
    :class:`~gridshell.reporting.result_fields.NotDeployedError` (a ValueError) for a failed or
    unconverged result, before anything is written.
    """
    if fmt not in WRITERS:
        raise ValueError(f"unknown export format {fmt!r}; expected one of {FORMATS}")
    out = Path(source).with_suffix(f".{fmt}") if out is None else Path(out)
    return WRITERS[fmt](build_model(ds, source), out)

"""The build files of a final design as the pipeline writes them, and the index that says,
for every design, what was written or why nothing was.

A design is buildable when its reference re-simulation converged; :func:`build_status` says
so (and why not) before :func:`write_design_files` writes the cut list and every export format
into the design's folder.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import xarray as xr

from gridshell.build.cutlist import CUT_LIST_FILES, cut_list, write_cut_list
from gridshell.build.export import FORMATS, export
from gridshell.io import write_atomically
from gridshell.reporting.result_fields import NotDeployedError, check_deployed, utilisation_note


def design_file_names(stem: str) -> list[str]:
    """Files of one buildable design, relative to its folder (snapshot VTUs not listed: they
    sit in ``{stem}_snapshots/``)."""
    return [*CUT_LIST_FILES, *(f"{stem}.{fmt}" for fmt in FORMATS), f"{stem}.pvd"]


def build_status(ds: xr.Dataset, source) -> dict:
    """``{"design", "buildable", "reason", "check", "utilisation"}`` of the result in ``ds``."""
    try:
        check_deployed(ds, source)
        reason = ""
    except NotDeployedError as exc:
        reason = str(exc)
    return {
        "design": Path(str(source)).stem,
        "buildable": not reason,
        "reason": reason,
        "check": ds.attrs.get("fitness_check", "not recorded"),
        "utilisation": utilisation_note(ds),
    }


def write_status(statuses: list[dict], path) -> list[Path]:
    """Write a list of :func:`build_status` as JSON."""
    text = json.dumps(statuses, indent=1, sort_keys=True)
    return write_atomically({Path(path): lambda tmp: tmp.write_text(text, encoding="utf-8")})


def write_design_files(ds: xr.Dataset, source, folder) -> list[Path]:
    """Cut list and every export of the design in ``ds`` into ``folder``, named after
    ``source``'s stem; raises NotDeployedError for a failed result before writing."""
    folder, stem = Path(folder), Path(str(source)).stem
    written = write_cut_list(cut_list(ds, source), folder)
    for fmt in FORMATS:
        written += export(ds, source, fmt, folder / f"{stem}.{fmt}")
    return written


def build_index(statuses: list[dict]) -> str:
    """Markdown index of the build files: one line per design, its files or why none."""
    rows = []
    for s in statuses:
        stem = s["design"]
        files = (
            ", ".join(
                f"[{name.removeprefix(stem)}]({stem}/{name})" for name in design_file_names(stem)
            )
            if s["buildable"]
            else f"not built: {s['reason']}"
        )
        rows.append(
            {
                "design": s["design"],
                "check": s["check"],
                "utilisation": s["utilisation"],
                "viewer": f"[{s['design']}.html](../viewer/{s['design']}.html)",
                "files": files,
            }
        )
    table = pd.DataFrame(rows).to_markdown(index=False)
    return (
        "# Build files of the final designs\n\n"
        "Cut lists (CSV in m, Markdown in mm) and exports for Rhino (.3dm), OBJ, JSON and "
        "ParaView (.vtu, .pvd with the buckling snapshots); docs/build.md describes them.\n\n"
        f"{table}\n"
    )

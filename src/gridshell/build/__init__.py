"""Files to build a design from: the cut list (CSV, Markdown) and exports for Rhino (.3dm),
OBJ, plain JSON and ParaView (VTU/PVD), all read from a result dataset."""

from gridshell.build.cutlist import CUT_LIST_FILES, CutList, cut_list, write_cut_list
from gridshell.build.design_files import (
    build_index,
    build_status,
    design_file_names,
    write_design_files,
    write_status,
)
from gridshell.build.export import FORMATS, export
from gridshell.build.model import BuildModel, build_model
from gridshell.build.plain import JSON_SCHEMA

__all__ = [
    "CUT_LIST_FILES",
    "FORMATS",
    "JSON_SCHEMA",
    "BuildModel",
    "CutList",
    "build_index",
    "build_model",
    "build_status",
    "cut_list",
    "design_file_names",
    "export",
    "write_cut_list",
    "write_design_files",
    "write_status",
]

"""Files to build a design from: the cut list (CSV, Markdown) and exports for Rhino (.3dm),
OBJ, plain JSON and ParaView (VTU/PVD), all read from a result dataset."""

from gridshell.build.cutlist import CUT_LIST_FILES, CutList, cut_list, write_cut_list

__all__ = ["CUT_LIST_FILES", "CutList", "cut_list", "write_cut_list"]

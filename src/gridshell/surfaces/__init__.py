"""Target surfaces: the paper's four shapes (eqs. 1-4) and user height fields from a formula."""

from gridshell.surfaces.formula import FormulaError, HeightFormula, parse_height_formula
from gridshell.surfaces.from_config import formula_target, target_from_config, target_from_file
from gridshell.surfaces.targets import KINDS, PAPER_TARGETS, Target, paper_target

__all__ = [
    "KINDS",
    "PAPER_TARGETS",
    "FormulaError",
    "HeightFormula",
    "Target",
    "formula_target",
    "paper_target",
    "parse_height_formula",
    "target_from_config",
    "target_from_file",
]

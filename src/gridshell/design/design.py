"""A gridshell design: a target, a rod count and a chromosome, with its derived geometry."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources

import numpy as np
import yaml

from gridshell.design.constraints import ConstraintReport, ConstraintSettings, check_constraints
from gridshell.design.genes import QuarterGeometry, check_rods_per_direction, decode, gene_names
from gridshell.design.layout import (
    FinalAngleReading,
    GridLayout,
    build_layout,
    check_final_angle_reading,
)
from gridshell.design.reachability import ReachabilityReport, check_reachability
from gridshell.surfaces import Target, paper_target


def paper_reference() -> dict:
    """The paper's facts and figures (``data/paper.yaml``)."""
    text = resources.files("gridshell").joinpath("data/paper.yaml").read_text()
    return yaml.safe_load(text)


@dataclass(frozen=True)
class Design:
    """Genes of a gridshell with ``n`` rods per direction for ``target``.

    Parameters
    ----------
    target : Target
        The surface the shell should take; its boundary ellipse (semi-axes ``a``, ``b`` in m)
        is the final boundary the rod ends are pulled onto.
    n : int
        Rods per direction (odd, >= 3); the grid has ``2 n`` rods.
    genes : array_like
        The chromosome in the order of :attr:`gene_names` (radii in m, angles in rad).
    final_angle_reading : {"polar", "parametric"}
        How final angles map to boundary points (see :mod:`gridshell.design.layout`).

    Raises
    ------
    ValueError
        For an invalid rod count, reading or gene vector (the message names the value).
    """

    target: Target
    n: int
    genes: np.ndarray = field(repr=False)
    final_angle_reading: FinalAngleReading = "polar"

    def __post_init__(self):
        check_rods_per_direction(self.n)
        check_final_angle_reading(self.final_angle_reading)
        object.__setattr__(self, "genes", np.array(self.genes, dtype=float))
        _ = self.quarter  # validates the gene vector now, not at first use

    @property
    def symmetric(self) -> bool:
        return bool(self.target.symmetric)

    @property
    def gene_names(self) -> list[str]:
        return gene_names(self.n, self.symmetric)

    @cached_property
    def quarter(self) -> QuarterGeometry:
        return decode(self.genes, self.n, self.symmetric)

    @cached_property
    def layout(self) -> GridLayout:
        return build_layout(self.quarter, self.target.a, self.target.b, self.final_angle_reading)

    def constraints(self, settings: ConstraintSettings | None = None) -> ConstraintReport:
        """GC1-GC6 (GC1/GC2 hold by construction for genes)."""
        return check_constraints(self.quarter, settings)

    def reachability(self) -> ReachabilityReport:
        return check_reachability(self.layout)


def paper_design(target_name: str, final_angle_reading: FinalAngleReading = "polar") -> Design:
    """The optimal 10-rod design of Table 2 for one of the paper's four targets.

    Parameters
    ----------
    target_name : {"hemisphere", "paraboloid", "gaussian", "semi-ellipsoid"}
        The paper target.
    final_angle_reading : {"polar", "parametric"}
        How the printed final angles are read (see :mod:`gridshell.design.layout`).

    Returns
    -------
    Design
        Five rods per direction with the printed chromosome.
    """
    table = paper_reference()["table2_optimal_chromosomes"]
    target = paper_target(target_name)
    return Design(target, 5, np.array(table[target_name], dtype=float), final_angle_reading)

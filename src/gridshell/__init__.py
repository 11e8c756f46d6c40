"""gridshell: inverse design of elastic gridshells with discrete elastic rods.

The public API in one place; each name lives in the layer that owns it:

- targets: :class:`Target`, :func:`paper_target`, :func:`target_from_config` (``surfaces``);
- designs: :class:`Design`, :func:`paper_design`, :func:`initial_genes` (``design``);
- forward simulation: :class:`SimulationSettings`, :func:`simulate`, :class:`SimulationResult`,
  :func:`find_equilibria` (``simulation``);
- inverse design: :func:`run_design`, :class:`FitnessSettings`, :class:`GASettings`,
  :class:`CMAESSettings`, :class:`RefineSettings` (``optimize``);
- results: :func:`simulation_dataset`, :func:`write_dataset`, :func:`read_dataset` (``io``).
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("gridshell")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0+unknown"

from gridshell.design.design import Design, paper_design
from gridshell.design.initial_guess import initial_genes
from gridshell.io import read_dataset, simulation_dataset, write_dataset
from gridshell.optimize.cmaes import CMAESSettings
from gridshell.optimize.evaluation import FitnessSettings
from gridshell.optimize.ga import GASettings
from gridshell.optimize.outcome import DesignOutcome
from gridshell.optimize.refine import RefineSettings
from gridshell.optimize.run import run_design
from gridshell.simulation import Imperfection, SimulationResult, SimulationSettings, simulate
from gridshell.simulation.equilibria import find_equilibria
from gridshell.surfaces import (
    PAPER_TARGETS,
    Target,
    formula_target,
    paper_target,
    target_from_config,
)

__all__ = [
    "PAPER_TARGETS",
    "CMAESSettings",
    "Design",
    "DesignOutcome",
    "FitnessSettings",
    "GASettings",
    "Imperfection",
    "RefineSettings",
    "SimulationResult",
    "SimulationSettings",
    "Target",
    "__version__",
    "find_equilibria",
    "formula_target",
    "initial_genes",
    "paper_design",
    "paper_target",
    "read_dataset",
    "run_design",
    "simulate",
    "simulation_dataset",
    "target_from_config",
    "write_dataset",
]

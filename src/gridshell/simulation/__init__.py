"""Forward simulation of a design: its settings, the solve with its diagnostics, the search for
other equilibria and the comparison of two buckled shapes."""

from gridshell.simulation.settings import (
    JOINTS,
    MODELS,
    SOLVERS,
    SYMMETRY,
    Imperfection,
    SimulationSettings,
)
from gridshell.simulation.simulate import SimulationResult, simulate, simulate_network

__all__ = [
    "JOINTS",
    "MODELS",
    "SOLVERS",
    "SYMMETRY",
    "Imperfection",
    "SimulationResult",
    "SimulationSettings",
    "simulate",
    "simulate_network",
]

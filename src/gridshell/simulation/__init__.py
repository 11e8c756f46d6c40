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
from gridshell.simulation.shape_fit import (
    FITNESS_MEASURES,
    LOOP_DISTANCE_REL,
    FitnessMeasure,
    ShapeFit,
    check_fitness_measure,
)
from gridshell.simulation.simulate import SimulationResult, simulate, simulate_network

__all__ = [
    "FITNESS_MEASURES",
    "JOINTS",
    "LOOP_DISTANCE_REL",
    "MODELS",
    "SOLVERS",
    "SYMMETRY",
    "FitnessMeasure",
    "Imperfection",
    "ShapeFit",
    "SimulationResult",
    "SimulationSettings",
    "check_fitness_measure",
    "simulate",
    "simulate_network",
]

"""Forward simulation of a design: its settings, the solve with its diagnostics, the exact
sensitivities of its equilibrium to the genes, the search for other equilibria and the
comparison of two buckled shapes."""

from gridshell.design.layout_derivatives import TopologyChangeError
from gridshell.simulation.outputs import (
    LOOP_KS_RHO,
    STRAIN_KS_RHO,
    OutputGradients,
    ks_max,
    output_gradients,
    strain_ks,
)
from gridshell.simulation.sensitivity import EquilibriumSensitivity, equilibrium_sensitivity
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
    "LOOP_KS_RHO",
    "MODELS",
    "SOLVERS",
    "STRAIN_KS_RHO",
    "SYMMETRY",
    "EquilibriumSensitivity",
    "FitnessMeasure",
    "Imperfection",
    "OutputGradients",
    "ShapeFit",
    "SimulationResult",
    "SimulationSettings",
    "TopologyChangeError",
    "check_fitness_measure",
    "equilibrium_sensitivity",
    "ks_max",
    "output_gradients",
    "simulate",
    "simulate_network",
    "strain_ks",
]

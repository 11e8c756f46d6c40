"""What defines a forward simulation besides the design: solver, model, resolution, joints,
tolerances, branch-selecting bias, and seeded imperfections for finding other equilibria."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Literal, get_args

import numpy as np

from gridshell.mechanics.section import Section
from gridshell.solvers.dynamic import DynamicSettings
from gridshell.solvers.static import StaticSettings

SolverName = Literal["static", "dynamic"]
ModelName = Literal["auto", "centreline", "full"]
SymmetryOption = Literal["auto", "none"]
JointMethod = Literal["shared", "spring-implicit", "spring-explicit"]
SOLVERS: tuple[str, ...] = get_args(SolverName)
MODELS: tuple[str, ...] = get_args(ModelName)
SYMMETRY: tuple[str, ...] = get_args(SymmetryOption)
JOINTS: tuple[str, ...] = get_args(JointMethod)


@dataclass(frozen=True)
class SimulationSettings:
    """Everything that defines a forward simulation besides the design.

    ``force_rtol`` sets the Newton force tolerance relative to the force scale EI / L² (L the
    mean rod length; the tolerance applied, in N, is recorded in the result); ``bias_gravity``
    (m/s²) gives the upward body force rho A g per unit length that selects the upward buckling
    mode early in the actuation.

    ``joint`` says how two rods meet at a crossing (paper section 3.2): "shared" (one node, the
    mapping method), "spring-implicit" (two nodes joined by a spring in the Newton system) or
    "spring-explicit" (the spring force of the previous time step applied as an external force;
    dynamic solver only). ``spring_stiffness`` is k_s as a multiple of EI: k_s = c EI / (1 m)²,
    in N, and each spring's stiffness is k_s / 1e-6 m (see
    :mod:`gridshell.mechanics.energies.spring`).

    ``coarse_nodes_per_cell`` (static solver only; None: plain solve) makes the solve nested:
    the biased continuation runs at that coarser resolution, its equilibrium is interpolated onto
    the ``nodes_per_cell`` network and finished there by Newton without bias (see
    :mod:`gridshell.simulation.nested`); its snapshots before full actuation are the coarse
    ones, interpolated.
    """

    solver: SolverName = "static"
    model: ModelName = "auto"
    nodes_per_cell: int = 4
    min_end_fraction: float = 0.05
    section: Section = field(default_factory=Section)
    bias_gravity: float = 9.81
    force_rtol: float = 1e-7
    max_iterations: int = 50
    static: StaticSettings = field(default_factory=StaticSettings)
    dynamic: DynamicSettings = field(default_factory=DynamicSettings)
    smallest_eigenvalue: bool = False
    snapshots: tuple[float, ...] = ()
    symmetry: SymmetryOption = "auto"
    joint: JointMethod = "shared"
    spring_stiffness: float = 10.0
    coarse_nodes_per_cell: int | None = None

    def __post_init__(self):
        if self.solver not in SOLVERS:
            raise ValueError(f"unknown solver {self.solver!r}; expected one of {SOLVERS}")
        if self.model not in MODELS:
            raise ValueError(f"unknown model {self.model!r}; expected one of {MODELS}")
        if self.symmetry not in SYMMETRY:
            raise ValueError(
                f"unknown symmetry option {self.symmetry!r}; expected one of {SYMMETRY}"
            )
        if not self.force_rtol > 0:
            raise ValueError(f"force_rtol must be > 0, got {self.force_rtol!r}")
        self._check_joint()
        self._check_coarse()
        end = 1.0 if self.solver == "static" else self.dynamic.total_time
        unit = "lambda" if self.solver == "static" else "time (s)"
        bad = [t for t in self.snapshots if not 0.0 <= t <= end]
        if bad:
            raise ValueError(
                f"snapshots {bad} outside [0, {end:g}]: for the {self.solver} "
                f"solver they are values of the actuation {unit}"
            )

    def _check_joint(self) -> None:
        if self.joint not in JOINTS:
            raise ValueError(f"unknown joint {self.joint!r}; expected one of {JOINTS}")
        if not (np.isfinite(self.spring_stiffness) and self.spring_stiffness > 0):
            raise ValueError(
                f"spring_stiffness (a multiple of EI) must be a positive number, "
                f"got {self.spring_stiffness!r}"
            )
        if self.joint == "spring-explicit" and self.solver != "dynamic":
            raise ValueError(
                f"joint 'spring-explicit' integrates the springs in time and needs "
                f"solver='dynamic', got solver={self.solver!r}"
            )

    def _check_coarse(self) -> None:
        coarse = self.coarse_nodes_per_cell
        if coarse is None:
            return
        if isinstance(coarse, bool) or int(coarse) != coarse or coarse < 1:
            raise ValueError(f"coarse_nodes_per_cell must be an integer >= 1, got {coarse!r}")
        if coarse >= self.nodes_per_cell:
            raise ValueError(
                f"coarse_nodes_per_cell ({coarse}) must be below nodes_per_cell "
                f"({self.nodes_per_cell})"
            )
        if self.solver != "static":
            raise ValueError(
                f"coarse_nodes_per_cell nests the static continuation; solver={self.solver!r}"
            )

    @property
    def network_joint(self) -> str:
        """Crossing representation the network needs: "shared" or "spring"."""
        return "shared" if self.joint == "shared" else "spring"

    def as_dict(self) -> dict:
        """Every setting as plain nested dicts (for provenance records)."""
        return asdict(self)


@dataclass(frozen=True)
class Imperfection:
    """A seeded imperfection that selects the buckling branch (used to look for other
    equilibria, :mod:`gridshell.simulation.equilibria`); both fields are out of plane (z).

    ``load`` (m/s²): largest acceleration of a smooth random body force rho A a(x, y) per unit
    length, added to the bias (static: pre-load and lambda <= bias_fraction; dynamic:
    t <= bias_time). ``shape`` (m): largest offset of a smooth random initial perturbation of
    the free nodes. The static pre-load at lambda = 0 would undo it, so with ``shape`` the static
    solver skips pre-load and bias (bias_gravity and ``load`` must then be 0). The field is a
    random combination of Chebyshev products T_i(x/L) T_j(y/L), i, j < ``modes``, scaled to a
    largest value of 1 over the nodes (L the largest rest coordinate).
    """

    load: float = 0.0
    shape: float = 0.0
    seed: int = 0
    modes: int = 3

    def __post_init__(self):
        for name in ("load", "shape"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"imperfection {name} must be finite, got {getattr(self, name)!r}")
        if self.modes < 1:
            raise ValueError(f"imperfection modes must be >= 1, got {self.modes!r}")

    def field(self, rest: np.ndarray) -> np.ndarray:
        """Smooth random field at rest positions (N, 3), largest |value| 1 (seeded)."""
        rng = np.random.default_rng(self.seed)
        coef = rng.standard_normal((self.modes, self.modes))
        scale = max(float(np.abs(rest[:, :2]).max()), 1e-12)
        values = np.polynomial.chebyshev.chebval2d(rest[:, 0] / scale, rest[:, 1] / scale, coef)
        return values / max(float(np.abs(values).max()), 1e-300)

    def describe(self) -> str:
        parts = []
        if self.load:
            parts.append(f"smooth random out-of-plane load up to {self.load:g} m/s^2")
        if self.shape:
            parts.append(f"smooth random initial out-of-plane offset up to {1e3 * self.shape:g} mm")
        return " + ".join(parts) + f" (seed {self.seed})" if parts else "no imperfection"

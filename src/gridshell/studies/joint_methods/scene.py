"""The Fig. 9 scene and the runs of the joint-method study: what to run, one run's settings."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gridshell.design.design import paper_reference
from gridshell.design.initial_guess import initial_quarter
from gridshell.design.layout import GridLayout, build_layout
from gridshell.mechanics.network import RodNetwork, gridshell_network
from gridshell.simulation import JOINTS, SimulationSettings
from gridshell.solvers.dynamic import DynamicSettings

FOOTPRINT_RADIUS = 0.5  # m
BOUNDARY_RADIUS = 0.4  # m
RODS_PER_DIRECTION = 5
METHODS = ("spring-explicit", "spring-implicit", "shared")
METHOD_LABELS = {
    "spring-explicit": "explicit spring",
    "spring-implicit": "implicit spring",
    "shared": "mapping (shared node)",
}
REFERENCE_CUTS = 8  # step halvings allowed in the reference run
REFERENCE_TOLERANCE_FACTOR = 1e-2
PAPER = paper_reference()["fig9_solver_comparison"]


@dataclass(frozen=True)
class SolverStudy:
    """What to run. ``spring_stiffness``: k_s / EI; ``time_steps`` in s; ``discretisations``:
    (name, nodes per cell) pairs; ``tolerance`` (m) separates correct from wrong; ``workers``
    parallel processes. Defaults: the paper's grid; nodes per cell 5 and 13, chosen to bring the
    shared-node DOFs close to the paper's 800 and 2048."""

    spring_stiffness: tuple[float, ...] = tuple(float(k) for k in PAPER["spring_stiffness_over_EI"])
    time_steps: tuple[float, ...] = tuple(float(t) for t in PAPER["time_steps"])
    discretisations: tuple[tuple[str, int], ...] = (("coarse", 5), ("fine", 13))
    methods: tuple[str, ...] = METHODS
    total_time: float = float(PAPER["total_time"])
    boundary_speed: float = float(PAPER["boundary_velocity"])
    tolerance: float = 1e-3
    force_rtol: float = SimulationSettings.force_rtol
    workers: int = 2

    def __post_init__(self):
        unknown = [m for m in self.methods if m not in JOINTS]
        if unknown:
            raise ValueError(f"unknown joint methods {unknown}; expected some of {JOINTS}")
        if not (self.spring_stiffness and self.time_steps and self.discretisations):
            raise ValueError("a study needs at least one k_s, time step and discretisation")
        if not (self.tolerance > 0 and self.workers >= 1):
            raise ValueError(
                f"need tolerance > 0 and workers >= 1, got {self.tolerance!r}, {self.workers!r}"
            )

    @classmethod
    def quick(cls, workers: int = 1) -> SolverStudy:
        """A small subset for tests: one k_s (10 EI), dt = 1e-2 s, 2 nodes per cell."""
        return cls(
            spring_stiffness=(10.0,),
            time_steps=(1e-2,),
            discretisations=(("coarse", 2),),
            workers=workers,
        )

    @property
    def actuation_time(self) -> float:
        """Time (s) for the rod ends to travel from the footprint to the final boundary."""
        return round((FOOTPRINT_RADIUS - BOUNDARY_RADIUS) / self.boundary_speed, 9)


@dataclass(frozen=True)
class Run:
    """One simulation of the grid; ``k_s`` is k_s / EI (unused by the shared method)."""

    method: str
    k_s: float
    dt: float
    discretisation: str
    nodes_per_cell: int
    reference: bool = False

    @property
    def cost(self) -> float:
        """Rough relative cost, to start the longest runs first."""
        return self.nodes_per_cell / self.dt


def scene_layout() -> GridLayout:
    """Layout of the Fig. 9 scene: 5 + 5 equally spaced rods on the circle of radius 0.5 m,
    ends moved radially onto the circle of radius 0.4 m."""
    quarter = initial_quarter((FOOTPRINT_RADIUS,) * 2, RODS_PER_DIRECTION, (BOUNDARY_RADIUS,) * 2)
    return build_layout(quarter, BOUNDARY_RADIUS, BOUNDARY_RADIUS)


def scene_network(nodes_per_cell: int, method: str) -> RodNetwork:
    """Rod network of the scene for a joint method (spring methods: two nodes per crossing)."""
    return gridshell_network(
        scene_layout(), nodes_per_cell, joint="shared" if method == "shared" else "spring"
    )


def run_settings(run: Run, study: SolverStudy) -> SimulationSettings:
    """Simulation settings of one run: dynamic, fixed time step (halving only for the reference,
    which also gets a tighter force tolerance)."""
    dynamic = DynamicSettings(
        dt=run.dt,
        total_time=study.total_time,
        actuation_time=study.actuation_time,
        max_dt_cuts=REFERENCE_CUTS if run.reference else 0,
    )
    rtol = study.force_rtol * (REFERENCE_TOLERANCE_FACTOR if run.reference else 1.0)
    spring = {} if run.method == "shared" else {"spring_stiffness": run.k_s}
    return SimulationSettings(
        solver="dynamic",
        joint=run.method,
        nodes_per_cell=run.nodes_per_cell,
        force_rtol=rtol,
        dynamic=dynamic,
        **spring,
    )


def planned_runs(study: SolverStudy) -> tuple[list[Run], list[Run]]:
    """(references, grid runs); the shared method runs once per (dt, discretisation)."""
    references = [
        Run("shared", np.nan, max(study.time_steps), name, k, reference=True)
        for name, k in study.discretisations
    ]
    runs = [
        Run(method, k_s, dt, name, k)
        for method in study.methods
        for k_s in (study.spring_stiffness if method != "shared" else (np.nan,))
        for dt in study.time_steps
        for name, k in study.discretisations
    ]
    return references, runs

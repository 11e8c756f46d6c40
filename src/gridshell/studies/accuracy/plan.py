"""What the accuracy study runs: the knobs of a forward solve and the sweeps around the default.

A :class:`Setting` is one point (solver, model, joint, edges per grid cell, Newton force
tolerance, static continuation, dynamic time step); :class:`AccuracyStudy` says which points
to run, the reference to compare them with, how often to time them and the error thresholds;
:func:`planned_settings` lists the runs, each setting once.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from gridshell.design.genes import check_rods_per_direction
from gridshell.optimize.evaluation import FitnessSettings
from gridshell.simulation import SimulationSettings
from gridshell.solvers.dynamic import DynamicSettings
from gridshell.solvers.static import StaticSettings
from gridshell.surfaces.targets import PAPER_TARGETS

KNOBS = (
    "default",
    "nodes_per_cell",
    "force_rtol",
    "first_step",
    "growth",
    "joint",
    "model",
    "solver",
    "grid",
)
KNOB_LABELS = {
    "default": "default",
    "nodes_per_cell": "edges per cell K",
    "force_rtol": "force tolerance",
    "first_step": "first step",
    "growth": "step growth",
    "joint": "joint (spring-implicit)",
    "model": "full model",
    "solver": "dynamic solver (dt, joint)",
    "grid": "K x force tolerance grid",
}
_DEFAULT = SimulationSettings()


@dataclass(frozen=True)
class Setting:
    """One point of the sweep: the knobs of a forward solve (``dt`` in s; the static knobs are
    left at their defaults for the dynamic solver and ``dt`` for the static one)."""

    solver: str = _DEFAULT.solver
    model: str = "centreline"  # what 'auto' picks for the paper's round rods
    joint: str = _DEFAULT.joint
    nodes_per_cell: int = _DEFAULT.nodes_per_cell
    force_rtol: float = _DEFAULT.force_rtol
    first_step: float = StaticSettings.first_step
    growth: float = StaticSettings.growth
    dt: float = DynamicSettings.dt

    def simulation_settings(self) -> SimulationSettings:
        """The :class:`~gridshell.simulation.simulate.SimulationSettings` of this point."""
        return SimulationSettings(
            solver=self.solver,
            model=self.model,
            joint=self.joint,
            nodes_per_cell=self.nodes_per_cell,
            force_rtol=self.force_rtol,
            static=replace(_DEFAULT.static, first_step=self.first_step, growth=self.growth),
            dynamic=replace(_DEFAULT.dynamic, dt=self.dt),
        )

    @property
    def label(self) -> str:
        """Short text, e.g. ``static centreline shared K=4 rtol=1e-07 step0=0.2 growth=5``."""
        head = (
            f"{self.solver} {self.model} {self.joint} K={self.nodes_per_cell} "
            f"rtol={self.force_rtol:.0e}"
        )
        if self.solver == "static":
            return f"{head} step0={self.first_step:g} growth={self.growth:g}"
        return f"{head} dt={self.dt:g}"


DEFAULT_SETTING = Setting()


@dataclass(frozen=True)
class AccuracyStudy:
    """What to run. One-at-a-time sweeps around ``Setting()`` (the library default):
    ``nodes_per_cell`` (edges per grid cell), ``force_rtol`` (Newton tolerance / (EI / L²)),
    ``first_steps`` and ``growths`` of the static continuation, spring-implicit joints at
    ``spring_nodes_per_cell``, the full model at ``full_nodes_per_cell``, the dynamic solver at
    ``dynamic_nodes_per_cell`` for each of ``dynamic_dts`` (s) and with each of
    ``dynamic_joints``; and the static grid ``grid_nodes_per_cell`` x ``grid_force_rtol``.

    Reference: static, ``reference_nodes_per_cell`` and ``reference_force_rtol``; a second
    solve at ``check_nodes_per_cell`` estimates its own error. ``repeats`` timed solves per
    setting after an untimed one (``slow_repeats`` and no untimed one for the dynamic solver
    and the full model: their kernels are warm and a run costs enough to time on its own).
    Thresholds: ``max_distance`` (m) and ``fitness_rtol`` (fitness error / fitness_ref);
    ``front_resolution``: errors within this relative margin count as equal on the Pareto
    fronts (see :func:`~gridshell.studies.accuracy.analysis.pareto_front`). ``strain_limit``:
    reference designs above it are not rankable by the optimiser (its own limit). Cost study:
    designs of ``scaling_target`` with ``rods_per_direction`` rods per direction,
    ``scaling_repeats`` timed solves each."""

    targets: tuple[str, ...] = PAPER_TARGETS
    nodes_per_cell: tuple[int, ...] = (1, 2, 3, 4, 6, 8, 12, 16, 24, 32)
    force_rtol: tuple[float, ...] = (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10)
    first_steps: tuple[float, ...] = (0.05, 0.1, 0.2, 0.5, 1.0)
    growths: tuple[float, ...] = (1.5, 2.0, 5.0, 10.0)
    spring_nodes_per_cell: tuple[int, ...] = (2, 4, 8)
    full_nodes_per_cell: tuple[int, ...] = (2, 4, 8)
    dynamic_nodes_per_cell: int = 4
    dynamic_dts: tuple[float, ...] = (1e-2, 2e-2, 5e-2, 1e-1)
    dynamic_joints: tuple[str, ...] = ("spring-explicit",)
    grid_nodes_per_cell: tuple[int, ...] = (1, 2, 4, 8)
    grid_force_rtol: tuple[float, ...] = (1e-2, 1e-4, 1e-6, 1e-7, 1e-8, 1e-10)
    reference_nodes_per_cell: int = 48
    reference_force_rtol: float = 1e-11
    check_nodes_per_cell: int = 32
    repeats: int = 3
    slow_repeats: int = 2
    max_distance: float = 1e-3
    fitness_rtol: float = 1e-2
    front_resolution: float = 1e-2
    strain_limit: float = FitnessSettings.strain_limit
    scaling_target: str = "gaussian"
    rods_per_direction: tuple[int, ...] = (5, 7, 9, 11, 13)
    scaling_repeats: int = 3

    def __post_init__(self):
        unknown = [t for t in self.targets if t not in PAPER_TARGETS]
        if unknown or not self.targets:
            raise ValueError(f"unknown targets {unknown}; expected some of {PAPER_TARGETS}")
        for n in self.rods_per_direction:
            check_rods_per_direction(n)
        if min(self.repeats, self.slow_repeats, self.scaling_repeats) < 1:
            raise ValueError("repeats must be >= 1")
        if not (self.max_distance > 0 and self.fitness_rtol > 0 and self.front_resolution >= 0):
            raise ValueError(
                f"thresholds must be > 0, got max_distance={self.max_distance!r}, "
                f"fitness_rtol={self.fitness_rtol!r}, "
                f"front_resolution={self.front_resolution!r}"
            )

    @classmethod
    def quick(cls, targets: tuple[str, ...] = ("hemisphere",)) -> AccuracyStudy:
        """Coarse sweeps for tests and CI smoke: one dynamic run at K = 1 and one
        explicit-spring run (which fails), a K = 16 reference."""
        return cls(
            targets=tuple(targets),
            nodes_per_cell=(1, 2, 4),
            force_rtol=(1e-4, 1e-7),
            first_steps=(0.5,),
            growths=(),
            spring_nodes_per_cell=(2,),
            full_nodes_per_cell=(2,),
            dynamic_nodes_per_cell=1,
            dynamic_dts=(1e-1,),
            grid_nodes_per_cell=(1, 2),
            grid_force_rtol=(1e-4, 1e-7),
            reference_nodes_per_cell=16,
            check_nodes_per_cell=8,
            repeats=2,
            slow_repeats=1,
            rods_per_direction=(5, 7),
            scaling_repeats=1,
        )

    @property
    def reference(self) -> Setting:
        """The static setting every run is compared with."""
        return Setting(
            nodes_per_cell=self.reference_nodes_per_cell, force_rtol=self.reference_force_rtol
        )


def planned_settings(study: AccuracyStudy) -> list[tuple[Setting, str]]:
    """(setting, knob) of every run, each setting once; the default comes first and a setting
    in several sweeps keeps the knob of the first."""
    d = DEFAULT_SETTING
    static = [(d, "default")]
    static += [(replace(d, nodes_per_cell=k), "nodes_per_cell") for k in study.nodes_per_cell]
    static += [(replace(d, force_rtol=r), "force_rtol") for r in study.force_rtol]
    static += [(replace(d, first_step=s), "first_step") for s in study.first_steps]
    static += [(replace(d, growth=g), "growth") for g in study.growths]
    static += [
        (replace(d, joint="spring-implicit", nodes_per_cell=k), "joint")
        for k in study.spring_nodes_per_cell
    ]
    static += [
        (replace(d, model="full", nodes_per_cell=k), "model") for k in study.full_nodes_per_cell
    ]
    static += [
        (replace(d, nodes_per_cell=k, force_rtol=r), "grid")
        for k in study.grid_nodes_per_cell
        for r in study.grid_force_rtol
    ]
    dynamic = replace(d, solver="dynamic", nodes_per_cell=study.dynamic_nodes_per_cell)
    static += [(replace(dynamic, dt=dt), "solver") for dt in study.dynamic_dts]
    static += [(replace(dynamic, joint=j), "solver") for j in study.dynamic_joints]
    seen, out = set(), []
    for setting, knob in static:
        if setting not in seen:
            seen.add(setting)
            out.append((setting, knob))
    return out

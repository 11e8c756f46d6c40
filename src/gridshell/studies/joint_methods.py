"""Paper Fig. 9 (section 5.1): which joint method reaches the right shell, and how fast.

Scene: a flat circular gridshell of radius 0.5 m with 5 + 5 equally spaced rods (E = 1 GPa,
r = 1 cm, the default :class:`~gridshell.mechanics.section.Section`) whose ends move at 0.01 m/s
onto a circle of radius 0.4 m (actuation 0.1 m / 0.01 m/s = 10 s), run for 12 s with the dynamic
solver at a FIXED time step (``max_dt_cuts=0``: a failing step is a failure). The grid is
joint method x k_s (multiples of EI) x dt x discretisation. The shared-node (mapping) method
has no spring: it runs once per (dt, discretisation) and its result is repeated along k_s.

Every run is compared with a reference at the same discretisation: the shared-node dynamic
solve at the largest time step of the study, with step halving allowed and a force tolerance
100 times tighter. It ends with the relaxation to a static equilibrium, so the time step only
decides which branch is followed, not the accuracy of the end state. Outcomes:

- *correct*: converged, and the largest node distance (per rod, at equal rest arc length,
  :func:`gridshell.simulation.comparison.node_distances`) to the reference or to one of its mirror
  images is at most ``tolerance`` (1 mm);
- *wrong*: converged farther away;
- *failed*: no convergence, blow-up (explicit springs) or a non-finite state.

Mirror images count because the scene has the 8 symmetries of the square grid and the
perfectly flat, symmetric grid buckles into one of several equivalent twins, picked by
round-off (the node order differs between a spring network and a shared-node one).

The figure and the files written are in :mod:`gridshell.reporting.joint_method_plots`.
"""

from __future__ import annotations

import json
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from itertools import repeat
from multiprocessing import get_context

import numpy as np
import pandas as pd
import xarray as xr

import gridshell
from gridshell.design.design import paper_reference
from gridshell.design.initial_guess import initial_quarter
from gridshell.design.layout import GridLayout, build_layout
from gridshell.io import cf_variable, to_json
from gridshell.mechanics.network import RodNetwork, gridshell_network
from gridshell.mechanics.section import Section
from gridshell.simulation import (
    JOINTS,
    SimulationResult,
    SimulationSettings,
    simulate_network,
)
from gridshell.simulation.comparison import mirror_node_distances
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
OUTCOMES = ("correct", "wrong", "failed")
CORRECT, WRONG, FAILED = range(3)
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


@dataclass(frozen=True)
class Measured:
    """A run's simulation result and the CPU time (s) its process spent on it; CPU time stays
    meaningful when other jobs share the machine, wall time (in the result) does not."""

    result: SimulationResult
    cpu_time: float


def simulate_run(run: Run, study: SolverStudy) -> Measured:
    """Simulate one run of the grid and measure it."""
    start = time.process_time()
    result = simulate_network(
        scene_network(run.nodes_per_cell, run.method), run_settings(run, study)
    )
    return Measured(result, time.process_time() - start)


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


def _warm_up() -> None:
    """Load the compiled kernels with two tiny runs, so that no timed run pays for it."""
    dynamic = DynamicSettings(dt=0.01, total_time=0.02, actuation_time=0.02, relax_steps=1)
    for method in ("shared", "spring-implicit"):
        simulate_network(
            scene_network(1, method),
            SimulationSettings(solver="dynamic", joint=method, nodes_per_cell=1, dynamic=dynamic),
        )


def _simulate_all(runs: list[Run], study: SolverStudy) -> list[Measured]:
    """Simulate ``runs`` (longest first) on ``study.workers`` processes; results in run order."""
    order = sorted(range(len(runs)), key=lambda i: -runs[i].cost)
    ordered = [runs[i] for i in order]
    if study.workers == 1:
        _warm_up()
        results = [simulate_run(r, study) for r in ordered]
    else:
        with ProcessPoolExecutor(
            study.workers, mp_context=get_context("spawn"), initializer=_warm_up
        ) as pool:
            results = list(pool.map(simulate_run, ordered, repeat(study)))
    out = [None] * len(runs)
    for i, result in zip(order, results, strict=True):
        out[i] = result
    return out


def shape_distance(
    network: RodNetwork, positions: np.ndarray, reference: SimulationResult
) -> float:
    """Largest node distance (m) from a shape to the reference or its nearest mirror image."""
    return float(
        mirror_node_distances(network, positions, reference.network, reference.positions).max()
    )


def classify(
    result: SimulationResult, reference: SimulationResult, tolerance: float
) -> tuple[int, float]:
    """(outcome code, max node distance in m; NaN when failed) of a run."""
    if not result.converged or not np.all(np.isfinite(result.positions)):
        return FAILED, np.nan
    distance = shape_distance(result.network, result.positions, reference)
    return (CORRECT if distance <= tolerance else WRONG), distance


def run_solver_study(study: SolverStudy | None = None) -> xr.Dataset:
    """Run the Fig. 9 grid and return its dataset (see :func:`study_dataset`).

    With ``workers > 1`` the runs go to spawned processes, so a script calling this must do so
    under ``if __name__ == "__main__":``."""
    study = study or SolverStudy()
    start = time.perf_counter()
    references, runs = planned_runs(study)
    measured = _simulate_all(references + runs, study)
    reference_measured = measured[: len(references)]
    reference_results = {
        run.discretisation: m for run, m in zip(references, reference_measured, strict=True)
    }
    for run, ref in zip(references, reference_measured, strict=True):
        if not ref.result.converged:
            raise RuntimeError(
                f"reference run ({run.discretisation}, dt={run.dt:g} s) did not "
                f"converge: {ref.result.reason}"
            )
    return study_dataset(
        study, runs, measured[len(references) :], reference_results, time.perf_counter() - start
    )


def _grid_index(study: SolverStudy, run: Run) -> list[tuple[int, int, int, int]]:
    """Cells of the (method, k_s, dt, discretisation) grid a run fills."""
    m = study.methods.index(run.method)
    t = study.time_steps.index(run.dt)
    d = [name for name, _ in study.discretisations].index(run.discretisation)
    ks = (
        range(len(study.spring_stiffness))
        if run.method == "shared"
        else [study.spring_stiffness.index(run.k_s)]
    )
    return [(m, k, t, d) for k in ks]


def study_dataset(
    study: SolverStudy,
    runs: list[Run],
    measured: list[Measured],
    references: dict[str, Measured],
    total_wall_time: float,
) -> xr.Dataset:
    """Dataset over (method, k_s, dt, discretisation): outcome, wall and CPU time, distance,
    DOFs."""
    shape = (
        len(study.methods),
        len(study.spring_stiffness),
        len(study.time_steps),
        len(study.discretisations),
    )
    outcome = np.full(shape, FAILED, dtype=np.int8)
    wall, cpu, distance, gap = (np.full(shape, np.nan) for _ in range(4))
    dofs, steps = np.zeros(shape, dtype=np.int64), np.zeros(shape, dtype=np.int64)
    reason = np.full(shape, "", dtype=object)
    for run, m in zip(runs, measured, strict=True):
        result = m.result
        code, dist = classify(result, references[run.discretisation].result, study.tolerance)
        for cell in _grid_index(study, run):
            outcome[cell], distance[cell], wall[cell] = code, dist, result.wall_time
            cpu[cell] = m.cpu_time
            gap[cell], dofs[cell], steps[cell] = result.joint_gap, result.n_dofs, result.steps
            reason[cell] = result.reason
    names = [name for name, _ in study.discretisations]
    ref = [references[name] for name in names]
    grid = ("method", "k_s", "dt", "discretisation")
    per_run = {  # name: (values, units, long name) over the grid
        "wall_time": (wall, "s", "wall-clock time of the run (to failure for failed runs)"),
        "cpu_time": (cpu, "s", "CPU time of the run's process (to failure for failed runs)"),
        "max_distance": (
            distance,
            "m",
            "largest node distance to the reference or its nearest mirror image (NaN: failed run)",
        ),
        "joint_gap": (gap, "m", "largest distance between spring-joined nodes at the end"),
        "dofs": (dofs, "1", "degrees of freedom of the model"),
        "steps": (steps, "1", "time and relaxation steps taken"),
        "reason": (reason.astype(str), "1", "solver status message"),
    }
    data = {
        "outcome": cf_variable(
            grid,
            outcome,
            "1",
            "outcome of the run against the shared-node reference",
            flag_values=np.arange(3, dtype=np.int8),
            flag_meanings=" ".join(OUTCOMES),
        ),
    }
    data |= {name: cf_variable(grid, *spec) for name, spec in per_run.items()}
    data |= {
        "reference_wall_time": cf_variable(
            "discretisation",
            [r.result.wall_time for r in ref],
            "s",
            "wall-clock time of the reference run",
        ),
        "reference_cpu_time": cf_variable(
            "discretisation", [r.cpu_time for r in ref], "s", "CPU time of the reference run"
        ),
        "reference_dofs": cf_variable(
            "discretisation",
            [r.result.n_dofs for r in ref],
            "1",
            "degrees of freedom of the reference run",
        ),
        "total_wall_time": cf_variable(
            (), total_wall_time, "s", "wall-clock time of the whole study, references included"
        ),
        "total_cpu_time": cf_variable(
            (),
            sum(m.cpu_time for m in [*measured, *references.values()]),
            "s",
            "CPU time of all runs, references included",
        ),
    }
    coords = {
        "method": cf_variable("method", list(study.methods), "1", "joint method at the crossings"),
        "k_s": cf_variable(
            "k_s",
            list(study.spring_stiffness),
            "1",
            "spring constant k_s / EI (k_s = c EI / (1 m)^2 in N, stiffness k_s / 1e-6 m)",
        ),
        "dt": cf_variable("dt", list(study.time_steps), "s", "fixed time step"),
        "discretisation": cf_variable("discretisation", names, "1", "discretisation name"),
        "nodes_per_cell": cf_variable(
            "discretisation", [k for _, k in study.discretisations], "1", "edges per grid cell"
        ),
    }
    return xr.Dataset(data, coords=coords, attrs=_attrs(study))


def _attrs(study: SolverStudy) -> dict:
    return {
        "Conventions": "CF-1.8",
        "title": "gridshell solver study (paper Fig. 9): joint methods, spring stiffness, "
        "time step",
        "history": f"{datetime.now(UTC).isoformat(timespec='seconds')} gridshell study solvers",
        "source": f"gridshell {gridshell.__version__}: dynamic solver, centreline model",
        "scene": to_json(
            {
                "footprint_radius_m": FOOTPRINT_RADIUS,
                "boundary_radius_m": BOUNDARY_RADIUS,
                "rods": 2 * RODS_PER_DIRECTION,
                "section": Section().as_dict(),
                "boundary_speed_m_per_s": study.boundary_speed,
                "actuation_time_s": study.actuation_time,
                "total_time_s": study.total_time,
            }
        ),
        "study": to_json(asdict(study)),
        "EI": float(min(Section().EI)),
        "EI_units": "N m2",
        "tolerance_m": study.tolerance,
        "classification": "correct: converged and max node distance <= tolerance to the "
        "shared-node reference (largest dt, step halving allowed, 100x "
        "tighter force tolerance) or one of its mirror images; wrong: "
        "converged farther; failed: no convergence, blow-up or NaN",
        "shared_method": "no spring: one run per (dt, discretisation), repeated along k_s",
        "paper_reported": json.dumps(PAPER["reported"], sort_keys=True),
    }


def study_table(ds: xr.Dataset) -> pd.DataFrame:
    """One row per run: method, k_s / EI, dt, discretisation, DOFs, outcome, time, distance."""
    rows = []
    for method in ds.method.values:
        stiffness = ds.k_s.values if method != "shared" else ds.k_s.values[:1]
        for k_s in stiffness:
            for dt in ds.dt.values:
                for disc in ds.discretisation.values:
                    cell = ds.sel({"method": method, "k_s": k_s, "dt": dt, "discretisation": disc})
                    rows.append(
                        {
                            "method": method,
                            "k_s/EI": "-" if method == "shared" else f"{k_s:g}",
                            "dt [s]": f"{dt:g}",
                            "discretisation": str(disc),
                            "dofs": int(cell.dofs),
                            "outcome": OUTCOMES[int(cell.outcome)],
                            "wall time [s]": float(cell.wall_time),
                            "CPU time [s]": float(cell.cpu_time),
                            "max dist [mm]": 1e3 * float(cell.max_distance),
                            "joint gap [mm]": 1e3 * float(cell.joint_gap),
                        }
                    )
    return pd.DataFrame(rows)

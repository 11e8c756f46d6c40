"""Timing and error of the accuracy study's forward solves.

Every run is timed (median wall and CPU time of a few repeats of
:func:`gridshell.simulation.simulate.simulate`, network construction included, after a numba
warm-up) and compared with a fine, tightly converged static reference by the max and RMS node
distance (m) at equal rest arc length, to the nearest mirror image of the reference
(:func:`gridshell.simulation.comparison.mirror_node_distances`).

Runs are *ok* (converged, stable equilibrium), *unstable* (converged to an equilibrium the
stability certificate rejects) or *failed* (no convergence, blow-up); failed runs keep their
time to failure and the solver's reason, with NaN errors.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, replace

import numpy as np

from gridshell.design.design import Design, paper_design
from gridshell.design.initial_guess import initial_genes
from gridshell.mechanics.symmetry import symmetry_group
from gridshell.simulation import SimulationResult, SimulationSettings, simulate
from gridshell.simulation.comparison import mirror_node_distances
from gridshell.solvers.dynamic import DynamicSettings
from gridshell.studies.accuracy.plan import DEFAULT_SETTING, AccuracyStudy, Setting
from gridshell.surfaces.targets import paper_target

STATUSES = ("ok", "unstable", "failed")
OK, UNSTABLE, FAILED = range(3)
#: CF flag attributes of a status variable and of a 0/1 (false/true) variable.
STATUS_FLAGS = dict(
    flag_values=np.arange(len(STATUSES), dtype=np.int8), flag_meanings=" ".join(STATUSES)
)
BOOLEAN_FLAGS = dict(flag_values=np.array([0, 1], dtype=np.int8), flag_meanings="false true")


@dataclass
class Measured:
    """The last of a setting's repeated solves, with the median wall and CPU time (s) per
    solve (network construction included)."""

    result: SimulationResult
    wall_time: float
    cpu_time: float
    repeats: int


@dataclass
class TargetRuns:
    """Everything measured on one target: the timed reference, its check solve at
    ``check_nodes_per_cell``, the reference's symmetry group (the mirror images the distances
    compare with) and one :class:`Measured` per planned setting (plan order)."""

    reference: Measured
    check: SimulationResult
    group: list[tuple[np.ndarray, np.ndarray]]
    runs: list[Measured]


def measure(
    design: Design, settings: SimulationSettings, repeats: int, warm: bool = False
) -> Measured:
    """Solve ``design`` ``repeats`` times; median wall (``time.perf_counter``) and CPU time.
    ``warm``: one untimed solve first (first-use costs of a new network size or code path)."""
    if warm:
        simulate(design, settings)
    walls, cpus, result = [], [], None
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        result = simulate(design, settings)
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    return Measured(result, float(np.median(walls)), float(np.median(cpus)), repeats)


def warm_up(settings: list[Setting]) -> None:
    """Load the compiled kernels of every (solver, model, joint) used, on tiny short runs (and
    the path that leaves an unstable equilibrium, on the semi-ellipsoid), untimed, so that no
    timed run pays for compilation."""
    short = DynamicSettings(dt=0.05, total_time=0.1, actuation_time=0.1, relax_steps=1)
    hemisphere = paper_design("hemisphere")
    for kind in dict.fromkeys((s.solver, s.model, s.joint) for s in settings):
        solver, model, joint = kind
        simulate(
            hemisphere,
            SimulationSettings(
                solver=solver, model=model, joint=joint, nodes_per_cell=1, dynamic=short
            ),
        )
    simulate(paper_design("semi-ellipsoid"), SimulationSettings(nodes_per_cell=1))


def status_of(result: SimulationResult) -> int:
    """OK, UNSTABLE or FAILED (not converged or a non-finite state)."""
    if not result.converged or not np.all(np.isfinite(result.positions)):
        return FAILED
    return OK if result.stability.stable else UNSTABLE


def unknowns(result: SimulationResult) -> int:
    """Unknowns of the last Newton system: the symmetry-reduced count when the solver used one
    (parsed from ``result.symmetry``), else the free DOFs."""
    found = re.search(r"-> (\d+) unknowns", result.symmetry)
    return int(found.group(1)) if found else int(result.n_free)


def shape_errors(
    result: SimulationResult, reference: SimulationResult, group=None
) -> tuple[float, float]:
    """(max, RMS) node distance (m) to the nearest mirror image of the reference; NaN for a
    failed run."""
    if status_of(result) == FAILED:
        return np.nan, np.nan
    d = mirror_node_distances(
        result.network, result.positions, reference.network, reference.positions, group
    )
    return float(d.max()), float(np.sqrt(np.mean(d**2)))


def measure_target(study: AccuracyStudy, name: str, plan) -> TargetRuns:
    """Reference, check solve and every planned setting on the Table 2 design ``name``. The
    dynamic solver and the full model get ``slow_repeats`` and no untimed solve, the rest
    ``repeats`` after one. RuntimeError if the reference does not converge."""
    design = paper_design(name)
    reference = measure(design, study.reference.simulation_settings(), 1)
    if status_of(reference.result) == FAILED:
        raise RuntimeError(f"reference of {name} did not converge: {reference.result.reason}")
    check = simulate(
        design,
        replace(study.reference, nodes_per_cell=study.check_nodes_per_cell).simulation_settings(),
    )
    group = symmetry_group(reference.result.network)
    runs = [
        measure(design, s.simulation_settings(), study.slow_repeats)
        if s.solver == "dynamic" or s.model == "full"
        else measure(design, s.simulation_settings(), study.repeats, warm=True)
        for s, _ in plan
    ]
    return TargetRuns(reference, check, group, runs)


def measure_scaling(study: AccuracyStudy) -> list[Measured]:
    """The default static setting on the area-based initial designs of ``scaling_target``, one
    per entry of ``rods_per_direction``: the cost against the rod count."""
    target = paper_target(study.scaling_target)
    settings = DEFAULT_SETTING.simulation_settings()
    return [
        measure(
            Design(target, n, initial_genes(target, n)), settings, study.scaling_repeats, warm=True
        )
        for n in study.rods_per_direction
    ]

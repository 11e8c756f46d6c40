"""Running the joint-method study: one run measured, all runs over worker processes, and the
outcome of a run against its reference (correct, wrong, failed)."""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from itertools import repeat
from multiprocessing import get_context

import numpy as np

from gridshell.mechanics.network import RodNetwork
from gridshell.simulation import SimulationResult, SimulationSettings, simulate_network
from gridshell.simulation.comparison import mirror_node_distances
from gridshell.solvers.dynamic import DynamicSettings
from gridshell.studies.joint_methods.scene import Run, SolverStudy, run_settings, scene_network

OUTCOMES = ("correct", "wrong", "failed")
CORRECT, WRONG, FAILED = range(3)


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


def warm_up() -> None:
    """Load the compiled kernels with two tiny runs, so that no timed run pays for it."""
    dynamic = DynamicSettings(dt=0.01, total_time=0.02, actuation_time=0.02, relax_steps=1)
    for method in ("shared", "spring-implicit"):
        simulate_network(
            scene_network(1, method),
            SimulationSettings(solver="dynamic", joint=method, nodes_per_cell=1, dynamic=dynamic),
        )


def simulate_all(runs: list[Run], study: SolverStudy) -> list[Measured]:
    """Simulate ``runs`` (longest first) on ``study.workers`` processes; results in run order."""
    order = sorted(range(len(runs)), key=lambda i: -runs[i].cost)
    ordered = [runs[i] for i in order]
    if study.workers == 1:
        warm_up()
        results = [simulate_run(r, study) for r in ordered]
    else:
        with ProcessPoolExecutor(
            study.workers, mp_context=get_context("spawn"), initializer=warm_up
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

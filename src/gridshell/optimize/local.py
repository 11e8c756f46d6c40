"""SLSQP on a design's genes with the exact gradients of its equilibrium, at one resolution.

A :class:`DesignPoints` simulates scaled genes ``u = (genes - lower) / (upper - lower)`` with
given fitness settings (their ``simulation`` fixes the resolution), records every simulated
point and serves SLSQP the search's eq. (22) measure and three constraints, all scaled to
order one: the KS aggregate of the axial strains <= the strain limit (a smooth upper bound of
the largest strain, :func:`gridshell.simulation.strain_ks`), the KS aggregate of the
stations' distances to the target <= the rod-loop bound, and the lowest free node >= 0
(GC7), with their gradients from the equilibrium's sensitivities
(:mod:`gridshell.simulation.outputs`). A point where the gradients do not exist (GC1-GC6 or
reachability fail, no stable equilibrium, a topology change of the network) scores ten times
the last objective, so the line search steps back from it.

Two phases of a design run use it: the local start (:func:`local_start`, at the search
resolution, before the optimiser) and the certification
(:mod:`gridshell.optimize.certify`, at the reference resolution, after it).

**Local start.** The area-based initial chromosome (eqs. 19-20) fits loosely: on every
target of the study it breaks the rod-loop bound (stations 17-97 % of R_eq from the target),
and on the 18-26-rod Gaussians also the strain limit. A global search started there spends
most of its budget finding the feasible region, and with some seeds never does (the 22-rod
Gaussian with three seeds of four, the 10-rod hemisphere with one, the semi-ellipsoid with
all). SLSQP from the same start, at the search resolution, reaches a valid design in about
a hundred simulations on the 22-rod Gaussian, the hemisphere and the semi-ellipsoid; the
optimiser's first generation then scores it beside the start (its mean stays at the start, so
it still explores: started at the local optimum, CMA-ES stayed in its basin). It is
deterministic: every seed gets the same one. The study's configuration runs 40
iterations (``search.local_start_iterations``); :func:`gridshell.optimize.run.run_design` and
``gridshell design`` run none unless asked (the paper's method).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import minimize

from gridshell.design.design import Design
from gridshell.design.layout_derivatives import TopologyChangeError
from gridshell.optimize.evaluation import (
    FitnessSettings,
    check_design,
    check_result,
)
from gridshell.simulation import equilibrium_sensitivity, output_gradients, simulate
from gridshell.solvers.linalg import single_threaded_blas

logger = logging.getLogger(__name__)

#: ``ftol`` of SLSQP on eq. (22) (scaled like the objective, see ``FIRST_STEP``).
TOLERANCE = 1e-7

#: Height (m) that counts as one unit of the GC7 constraint (SLSQP wants scaled constraints).
GROUND_SCALE = 0.01

#: Length of SLSQP's first step in scaled genes. Its first quasi-Newton matrix is the identity,
#: so the objective is scaled to make its gradient this long at the start; unscaled, eq. (22)'s
#: gradient (of order 1-10 per gene range) sends the first step to the bounds, far from the
#: start, and the line search seldom finds its way back.
FIRST_STEP = 0.1


class DesignPoints:
    """Simulations of scaled genes ``u`` (cached) with ``settings`` (their resolution), with
    the measure, its constraints and their gradients for SLSQP; every simulated point is
    recorded (genes, fitness or +inf, reason, graded value). A design that fails GC1-GC6 or
    reachability is not simulated and not recorded."""

    def __init__(self, target, n: int, settings: FitnessSettings, lower, upper):
        self.target, self.n, self.settings = target, n, settings
        self.lower, self.span = lower, upper - lower
        self.cache: dict[bytes, tuple | None] = {}
        self.rows: list[np.ndarray] = []
        self.scaled: list[np.ndarray] = []  # the scaled genes u of each row
        self.values: list[float] = []
        self.reasons: list[str] = []
        self.graded: list[float] = []
        self.differentiable: list[tuple[float, np.ndarray]] = []  # (graded value, u)
        self.last = 1.0
        self.n_simulations = 0

    def __call__(self, u: np.ndarray):
        key = np.asarray(u, dtype=float).tobytes()
        if key not in self.cache:
            self.cache[key] = self._evaluate(np.asarray(u, dtype=float))
        return self.cache[key]

    def _evaluate(self, u: np.ndarray):
        if not np.all(np.isfinite(u)):
            return None  # a failed SLSQP step
        genes = self.lower + np.clip(u, 0.0, 1.0) * self.span
        design = Design(self.target, self.n, genes, self.settings.final_angle_reading)
        if check_design(design, self.settings) is not None:
            return None  # GC1-GC6 or reachability: no simulation
        result = simulate(design, self.settings.simulation)
        self.n_simulations += 1
        verdict = check_result(result, self.settings)
        self.rows.append(genes)
        self.scaled.append(u)
        self.values.append(verdict.fitness)
        self.reasons.append(verdict.reason)
        self.graded.append(verdict.graded)
        if not (result.converged and result.stability.stable):
            return None
        try:
            gradients = output_gradients(
                equilibrium_sensitivity(design, self.settings.simulation, result), self.target
            )
        except (TopologyChangeError, ValueError) as exc:
            logger.debug("no sensitivities at this point: %s", exc)
            return None
        self.differentiable.append((verdict.graded, u))
        return gradients

    @property
    def any_valid(self) -> bool:
        return bool(np.isfinite(self.values).any())

    def objective(self, u):
        g = self(u)
        if g is None:
            return 10.0 * self.last
        station = self.settings.measure == "station"
        self.last = g.station_fitness if station else g.fitness
        return self.last

    def objective_gradient(self, u):
        g = self(u)
        if g is None:
            return np.zeros_like(u)
        station = self.settings.measure == "station"
        return (g.d_station_fitness if station else g.d_fitness) * self.span

    def constraints(self, u):
        g, limit = self(u), self.settings.strain_limit
        if g is None:
            return -np.ones(3)
        return np.array([(limit - g.strain_ks) / limit, 1.0 - g.loop_ks, g.z_min / GROUND_SCALE])

    def constraint_gradients(self, u):
        g, limit = self(u), self.settings.strain_limit
        if g is None:
            return np.zeros((3, len(u)))
        return np.array(
            [
                -g.d_strain_ks * self.span / limit,
                -g.d_loop_ks * self.span,
                g.d_z_min * self.span / GROUND_SCALE,
            ]
        )


def best_index(points: DesignPoints) -> int:
    """The best valid evaluation (eq. 22), else the one nearest to validity (graded value)."""
    return int(np.argmin(np.where(np.isfinite(points.values), points.values, points.graded)))


def best_point(points: DesignPoints) -> tuple[float, np.ndarray]:
    """Fitness and scaled genes of :func:`best_index`."""
    best = best_index(points)
    return float(points.values[best]), points.scaled[best]


def slsqp(points: DesignPoints, max_iterations: int, tolerance: float) -> None:
    """SLSQP (module docstring) from the best evaluation of ``points`` (:func:`best_point`),
    started again from the best valid evaluation while a run ends with a better one and
    iterations of ``max_iterations`` remain (``tolerance``: its ``ftol``): SLSQP often
    stops early, where a step met a point without gradients or its merit function stalled."""
    remaining = max_iterations
    best, start = best_point(points)
    while remaining > 0:
        length = float(np.linalg.norm(points.objective_gradient(start)))
        scale = FIRST_STEP / length if length > 0 else 1.0
        run = minimize(
            lambda u, scale=scale: scale * points.objective(u),
            start,
            jac=lambda u, scale=scale: scale * points.objective_gradient(u),
            method="SLSQP",
            bounds=[(0.0, 1.0)] * len(start),
            constraints=[
                {"type": "ineq", "fun": points.constraints, "jac": points.constraint_gradients}
            ],
            options={"maxiter": remaining, "ftol": scale * tolerance},
        )
        remaining -= max(int(run.nit), 1)
        previous = best
        best, start = best_point(points)
        if not best < previous - tolerance:
            return


@dataclass(frozen=True)
class LocalStart:
    """The outcome of :func:`local_start`: the chromosome the optimiser starts from
    (``genes``), its eq. (22) fitness (+inf when no evaluation was valid) and verdict
    (``reason``), the simulations run and their wall time (s)."""

    genes: np.ndarray
    fitness: float
    reason: str
    n_simulations: int
    simulation_time: float


@single_threaded_blas
def local_start(
    target,
    n: int,
    genes: np.ndarray,
    settings: FitnessSettings,
    lower: np.ndarray,
    upper: np.ndarray,
    max_iterations: int,
) -> LocalStart:
    """SLSQP from ``genes`` with the search's fitness ``settings`` (its resolution; rod loops
    always rejected) for at most ``max_iterations`` iterations; the best valid evaluation (by
    eq. (22)), else the one nearest to validity (graded value), else ``genes`` itself when it
    cannot be simulated (module docstring). BLAS runs on one thread, as in a design run: SLSQP
    follows round-off."""
    started = time.perf_counter()
    points = DesignPoints(target, n, replace(settings, reject_loops=True), lower, upper)
    points(np.clip((genes - lower) / (upper - lower), 0.0, 1.0))
    if not points.rows:
        why = "GC1-GC6 or reachability fail: not simulated"
        return LocalStart(np.array(genes), np.inf, why, 0, time.perf_counter() - started)
    slsqp(points, max_iterations, TOLERANCE)
    best = best_index(points)
    outcome = LocalStart(
        genes=np.array(points.rows[best]),
        fitness=float(points.values[best]),
        reason=points.reasons[best],
        n_simulations=points.n_simulations,
        simulation_time=time.perf_counter() - started,
    )
    logger.info(
        "local start: %s (fitness %.5g) after %d simulations, from %s",
        outcome.reason,
        outcome.fitness,
        outcome.n_simulations,
        points.reasons[0],
    )
    return outcome

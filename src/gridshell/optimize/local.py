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

**Constraint continuation.** SLSQP started far outside the limits can stop there: from the
26-rod Gaussian's initial chromosome (strain 2.6 times the limit, stations 34 % of R_eq from
the target, 6.8 times the loop bound) it ended after 203 simulations at 1.7 % strain with
loops of 29 % of R_eq. When plain SLSQP finds no valid design, the local start runs it again
from the start, with the constraints tightened over ``STAGES`` stages
(:func:`continuation`): each limit the start breaks is relaxed to its value there raised to
a power that falls linearly to 0 (the strain and loop ratios) or scaled by a factor that
does (the depth below the ground), and each stage runs its share of the iterations from the
best evaluation so far; the last stage has the true limits. On the 26-rod Gaussian it ends
valid. It is not the first choice because it does not always win: from the 22-rod
Gaussian's start plain SLSQP ends valid and the continuation stalls 0.1 mm below the ground.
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

#: Stages of the local start's constraint continuation (module docstring).
STAGES = 4

#: Moves of the local start's first point off topology changes (:func:`first_point`).
START_MOVES = 4


@dataclass(frozen=True)
class Relaxation:
    """How far a stage relaxes the constraints: ``strain`` and ``loop`` multiply the strain
    limit and the rod-loop bound (>= 1), ``depth`` (m, >= 0) is admitted below the ground."""

    strain: float = 1.0
    loop: float = 1.0
    depth: float = 0.0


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
        self.relaxation = Relaxation()
        self.topology_change: TopologyChangeError | None = None  # of the last simulation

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
        self.topology_change = None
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
            if isinstance(exc, TopologyChangeError):
                self.topology_change = exc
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
        g, r = self(u), self.relaxation
        if g is None:
            return -np.ones(3)
        limit = self.settings.strain_limit * r.strain
        return np.array(
            [
                (limit - g.strain_ks) / limit,
                (r.loop - g.loop_ks) / r.loop,
                (g.z_min + r.depth) / GROUND_SCALE,
            ]
        )

    def constraint_gradients(self, u):
        g, r = self(u), self.relaxation
        if g is None:
            return np.zeros((3, len(u)))
        limit = self.settings.strain_limit * r.strain
        return np.array(
            [
                -g.d_strain_ks * self.span / limit,
                -g.d_loop_ks * self.span / r.loop,
                g.d_z_min * self.span / GROUND_SCALE,
            ]
        )


def best_index(points: DesignPoints) -> int:
    """The best valid evaluation (eq. 22), else the one nearest to validity (graded value: an
    infeasible design's graded value can lie below a valid one's eq. (22))."""
    values = np.asarray(points.values)
    return int(np.argmin(values if np.isfinite(values).any() else points.graded))


def best_point(points: DesignPoints) -> tuple[float, np.ndarray]:
    """Fitness and scaled genes of :func:`best_index`."""
    best = best_index(points)
    return float(points.values[best]), points.scaled[best]


def slsqp(
    points: DesignPoints, max_iterations: int, tolerance: float, start: np.ndarray | None = None
) -> None:
    """SLSQP (module docstring) from the scaled genes ``start`` (None: the best evaluation of
    ``points``, :func:`best_point`), started again from the best valid evaluation while a run
    ends with a better one and iterations of ``max_iterations`` remain (``tolerance``: its
    ``ftol``): SLSQP often stops early, where a step met a point without gradients or its
    merit function stalled."""
    remaining = max_iterations
    best, found = best_point(points)
    start = found if start is None else start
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


def first_point(points: DesignPoints, u: np.ndarray) -> tuple[object, np.ndarray]:
    """Simulate the scaled genes ``u`` and return their output gradients (None without) and
    the point; when the layout changes topology within the derivative stencil, the gene that
    changes it steps three times that change away, up to ``START_MOVES`` times: the 18-rod
    Gaussian's area-based chromosome has a rod angle where a crossing appears, and SLSQP
    stops at once at a point without gradients."""
    for _ in range(START_MOVES):
        first, change = points(u), points.topology_change
        if first is not None or change is None or change.gene is None:
            return first, u
        u = u.copy()
        i = change.gene
        u[i] = np.clip(u[i] - 3.0 * change.change / points.span[i], 0.0, 1.0)
    return points(u), u


def continuation(start, strain_limit: float, max_iterations: int) -> list[tuple[Relaxation, int]]:
    """The stages of the local start and their SLSQP iterations, from the output gradients
    ``start`` of its first point (:class:`~gridshell.simulation.outputs.OutputGradients`, None
    when it has none): stage ``k`` of ``K = min(STAGES, max_iterations)`` relaxes the strain
    and loop ratios ``rho >= 1`` the start has to ``rho ** (1 - k / K)`` and admits
    ``1 - k / K`` of its depth below the ground, so the last stage is exact; the iterations are
    split evenly, the later stages getting the remainder. One exact stage when the start
    breaks no limit or has no gradients to relax from."""
    if start is None:
        return [(Relaxation(), max_iterations)]
    strain = max(1.0, start.strain_ks / strain_limit)
    loop = max(1.0, start.loop_ks)
    depth = max(0.0, -start.z_min)
    if (strain, loop, depth) == (1.0, 1.0, 0.0):
        return [(Relaxation(), max_iterations)]
    count = max(1, min(STAGES, max_iterations))
    base, extra = divmod(max_iterations, count)
    stages = []
    for k in range(count):
        t = 1.0 - (k + 1) / count
        stages.append((Relaxation(strain**t, loop**t, depth * t), base + (k >= count - extra)))
    return stages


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
    always rejected) for at most ``max_iterations`` iterations, and when that finds no valid
    design the constraint continuation (:func:`continuation`) from ``genes`` for as many more;
    the best valid evaluation (by eq. (22)), else the one nearest to validity (graded value),
    else ``genes`` itself when it cannot be simulated (module docstring). BLAS runs on one
    thread, as in a design run: SLSQP follows round-off."""
    started = time.perf_counter()
    settings = replace(settings, reject_loops=True)
    u = np.clip((genes - lower) / (upper - lower), 0.0, 1.0)
    points = DesignPoints(target, n, settings, lower, upper)
    first, u = first_point(points, u)
    if not points.rows:
        why = "GC1-GC6 or reachability fail: not simulated"
        return LocalStart(np.array(genes), np.inf, why, 0, time.perf_counter() - started)
    slsqp(points, max_iterations, TOLERANCE, start=u)
    phases = [points]
    if not points.any_valid and first is not None:
        staged = DesignPoints(target, n, settings, lower, upper)
        staged(u)
        stages = continuation(first, settings.strain_limit, max_iterations)
        for k, (relaxation, iterations) in enumerate(stages):
            staged.relaxation = relaxation
            slsqp(staged, iterations, TOLERANCE, start=u if k == 0 else None)
        phases.append(staged)
    chosen = min(phases, key=lambda p: (not p.any_valid, p.graded[best_index(p)]))
    best = best_index(chosen)
    outcome = LocalStart(
        genes=np.array(chosen.rows[best]),
        fitness=float(chosen.values[best]),
        reason=chosen.reasons[best],
        n_simulations=sum(p.n_simulations for p in phases),
        simulation_time=time.perf_counter() - started,
    )
    logger.info(
        "local start: %s (fitness %.5g) after %d simulations, from %s",
        outcome.reason,
        outcome.fitness,
        outcome.n_simulations,
        points.reasons[0],
    )
    if len(phases) > 1:
        logger.info("local start: constraint continuation after plain SLSQP found no valid design")
    return outcome

"""The final phase of a design run: choose and polish the design where it is reported.

The search explores at a cheap resolution (``FitnessSettings.simulation``, e.g. 4 edges per
cell), whose discretisation errs: its optimum can sit exactly where the coarse model
underestimates the strain or the fitness, and fail the checks at the reference resolution
the tables quote. Certification therefore judges and polishes at the reference resolution
(``CertifySettings.simulation``, by default a nested solve: the search resolution's
continuation, finished at the reference resolution, :mod:`gridshell.simulation.nested`):

1. **Candidates.** The ``candidates`` best distinct designs of the search (by the values it
   passes: eq. (22) of its feasible designs, or graded values when it found none) are
   evaluated at the reference resolution with every check of the search (Fig. 8: GC1-GC7,
   reachability, converged, stable, strain limit).
2. **Local phase.** SLSQP (scipy, :func:`gridshell.optimize.local.slsqp`) from the best valid
   candidate (or, when none is valid, the one nearest to validity by the graded value of
   :mod:`gridshell.optimize.evaluation`): eq. (22) subject to the strain limit, the rod-loop
   bound and GC7, all with the exact gradients of the equilibrium. Each point is a fresh
   reference simulation, the same protocol the final re-simulation repeats.
3. **Feasibility steps.** When no reference evaluation is valid yet, up to
   ``restoration_steps`` Gauss-Newton steps from the differentiable evaluation nearest to
   validity (graded value): the least-norm change of the scaled genes that brings every
   linearised constraint below ``RESTORATION_MARGIN`` up to it; a step that ends nearer but
   not valid is taken and the margin doubled, one that does not is shortened fourfold.
   SLSQP can stall just outside the strain limit: at 32 edges per cell a rod end's edge
   count changes every ~1e-4 of a gene, so the reference outputs jump by a little there and
   its line search on objective plus penalty stops; these steps look at the constraints only.
4. **Answer.** The best valid design of all reference evaluations (a rod loop makes a design
   invalid, :mod:`gridshell.optimize.evaluation`). When there is none, the search's best
   design is kept and the reason says why it fails at the reference resolution.

Every reference evaluation is recorded (genes, fitness, reason), and its simulation time, so
the run can report its cost in simulations of the reference resolution.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace

import numpy as np

from gridshell.optimize.evaluation import OK, FitnessSettings
from gridshell.optimize.local import DesignPoints, slsqp
from gridshell.simulation import SimulationSettings

logger = logging.getLogger(__name__)


#: First target of a feasibility step, in units of each scaled constraint (strain: of the
#: limit; rod loop: of its bound; GC7: of ``GROUND_SCALE``).
RESTORATION_MARGIN = 0.01


@dataclass(frozen=True)
class CertifySettings:
    """The reference resolution and the effort spent there.

    ``simulation``: forward-simulation settings of the reference resolution (the pipeline passes
    those of ``config["reference"]``, so the final re-simulation repeats them exactly);
    ``candidates``: best distinct feasible search designs evaluated there; ``max_iterations``:
    SLSQP iterations of the local phase (0: none); ``tolerance``: its ``ftol``;
    ``restoration_steps``: feasibility steps when no reference evaluation is valid (0: none).
    """

    simulation: SimulationSettings = field(
        default_factory=lambda: SimulationSettings(nodes_per_cell=32, coarse_nodes_per_cell=4)
    )
    candidates: int = 4
    max_iterations: int = 30
    tolerance: float = 1e-7
    restoration_steps: int = 4

    def __post_init__(self):
        for name, least in (("candidates", 1), ("max_iterations", 0), ("restoration_steps", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise ValueError(f"certify {name} must be an integer >= {least}, got {value!r}")
        if not (np.isfinite(self.tolerance) and 0 < self.tolerance < 1):
            raise ValueError(f"certify tolerance must lie in (0, 1), got {self.tolerance!r}")


@dataclass(frozen=True)
class CertifyOutcome:
    """The certified design and every evaluation at the reference resolution.

    ``genes``/``fitness``/``reason``: the answer (``reason`` "ok" when valid there);
    ``evaluated_genes (k, d)``, ``evaluated_fitness (k,)`` (+inf when invalid),
    ``evaluated_reasons``: all reference evaluations in order (candidates first);
    ``n_candidates``: how many of them were search candidates; ``n_simulations``: forward
    simulations run; ``simulation_time``: their wall time (s); ``nodes_per_cell``: the
    reference resolution.
    """

    genes: np.ndarray
    fitness: float
    reason: str
    evaluated_genes: np.ndarray
    evaluated_fitness: np.ndarray
    evaluated_reasons: tuple[str, ...]
    n_candidates: int
    n_simulations: int
    simulation_time: float
    nodes_per_cell: int

    @property
    def valid(self) -> bool:
        return self.reason == OK


def distinct_best(genes: np.ndarray, fitness: np.ndarray, k: int) -> np.ndarray:
    """The ``k`` lowest-fitness distinct feasible rows of ``genes`` (best first)."""
    order = np.argsort(fitness, kind="stable")
    chosen: list[np.ndarray] = []
    for i in order:
        if not np.isfinite(fitness[i]) or len(chosen) == k:
            break
        if not any(np.array_equal(genes[i], c) for c in chosen):
            chosen.append(genes[i])
    return np.array(chosen)


def _restore(points: DesignPoints, steps: int) -> None:
    """Feasibility steps (module docstring, step 3) until a reference evaluation is valid."""
    if not points.differentiable:
        return
    graded, u = min(points.differentiable, key=lambda pair: pair[0])
    margin, scale = RESTORATION_MARGIN, 1.0
    for _ in range(steps):
        c, jacobian = points.constraints(u), points.constraint_gradients(u)
        short = c < margin
        if not short.any():
            return  # the constraints hold: what fails is not differentiable here
        step = np.linalg.lstsq(jacobian[short], margin - c[short], rcond=None)[0]
        trial = np.clip(u + scale * step, 0.0, 1.0)
        differentiable, simulated = len(points.differentiable), points.n_simulations
        points(trial)
        outcome = points.reasons[-1] if points.n_simulations > simulated else "not simulated"
        logger.info("feasibility step (margin %g, x %g): %s", margin, scale, outcome)
        if points.any_valid:
            return
        if len(points.differentiable) > differentiable and points.differentiable[-1][0] < graded:
            graded, u = points.differentiable[-1]
            margin, scale = 2.0 * margin, 1.0  # nearer, still short: aim further inside
        else:
            scale /= 4.0  # farther or not differentiable: a shorter step of the same kind


def certify(
    target,
    n: int,
    search_genes: np.ndarray,
    search_fitness: np.ndarray,
    fitness_settings: FitnessSettings,
    lower: np.ndarray,
    upper: np.ndarray,
    settings: CertifySettings,
) -> CertifyOutcome:
    """Certify a search (all its evaluated ``search_genes`` (k, d) and ``search_fitness`` (k,),
    +inf infeasible) at the reference resolution; see the module docstring."""
    reference = replace(fitness_settings, simulation=settings.simulation, reject_loops=True)
    candidates = distinct_best(search_genes, search_fitness, settings.candidates)
    if len(candidates) == 0:
        raise ValueError("certify needs at least one feasible design of the search")
    started = time.perf_counter()
    points = DesignPoints(target, n, reference, lower, upper)
    scaled = (candidates - lower) / (upper - lower)
    for u in scaled:
        points(u)
    if settings.max_iterations > 0 and points.rows:
        slsqp(points, settings.max_iterations, settings.tolerance)
    if not points.any_valid:
        _restore(points, settings.restoration_steps)
    genes, fitness = np.array(points.rows), np.array(points.values, dtype=float)
    reasons = points.reasons
    valid = np.flatnonzero(np.isfinite(fitness))
    answer = int(valid[np.argmin(fitness[valid])]) if len(valid) else None
    if answer is None:
        why = reasons[0] if reasons else "GC1-GC6 or reachability fail"
        answer_genes, answer_fitness, answer_reason = candidates[0], float("inf"), why
    else:
        answer_genes, answer_fitness, answer_reason = genes[answer], float(fitness[answer]), OK
    logger.info(
        "certified at %d edges per cell: %s (fitness %.5g) after %d reference evaluations",
        settings.simulation.nodes_per_cell,
        answer_reason,
        answer_fitness,
        len(fitness),
    )
    return CertifyOutcome(
        genes=np.array(answer_genes),
        fitness=answer_fitness,
        reason=answer_reason,
        evaluated_genes=genes,
        evaluated_fitness=fitness,
        evaluated_reasons=tuple(reasons),
        n_candidates=len(candidates),
        n_simulations=points.n_simulations,
        simulation_time=time.perf_counter() - started,
        nodes_per_cell=settings.simulation.nodes_per_cell,
    )

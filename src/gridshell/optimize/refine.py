"""Local least-squares refinement of a design (after the GA or CMA-ES search).

**Residual.** Signed distances (m) from the simulated shape to the target surface, sampled on
every rod at fixed fractions ``(k + 1/2) / K`` of its rest arc length (linear interpolation
between nodes) and weighted by ``sqrt(L_rod / K)``, so ``1/2 |r|^2`` approximates
``1/2 sum_rods integral d^2 ds`` (m^3). The residual length ``2 n K`` is the same for every
design of ``n`` rods per direction, even when the node count changes with the genes. The sign
is that of ``z - f(x, y)`` (above the surface: positive), which keeps the residual smooth
through zero.

**Sensitivities.** Forward finite differences through the static equilibrium: every perturbed
design is solved with ``simulate(..., warm_start=base)`` from the equilibrium of the current
iterate, one Newton solve that stays on its buckling branch (``genes + 1`` solves per
Jacobian). The step is ``fd_step`` times each gene's bound range, taken backwards at an upper
bound or when the forward design does not converge; a column whose two steps both fail is 0.

**Solve.** ``scipy.optimize.least_squares`` (``method="trf"``, gene bounds, ``x_scale`` = bound
ranges). Eq. (22) is a mean *absolute* residual over the nodes, so the default loss is
``"soft_l1"`` with ``f_scale = loss_scale * rms(r_start)``: quadratic for small distances and
close to the L1 norm beyond, which tracks eq. (22) better than plain least squares. A trial
design that fails a check of the fitness (GC1-GC6, reachability, convergence, stability, GC7,
strain) gets a constant residual ten times the starting one, so the trust region rejects the
step.

**Acceptance.** The least-squares solution and the best valid iterate (by eq. (22)) are
re-evaluated from scratch by the :class:`~gridshell.optimize.evaluation.FitnessEvaluator` (full
actuation protocol, as during the search); the better valid one is accepted when its eq. (22)
fitness is not worse than the start's. Every forward simulation is counted.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np
from scipy.optimize import least_squares

from gridshell.design.design import Design
from gridshell.optimize.evaluation import (
    OK,
    Evaluation,
    FitnessEvaluator,
    check_design,
    check_result,
)
from gridshell.simulation import SimulationResult, simulate

logger = logging.getLogger(__name__)

#: ``scipy.optimize.least_squares`` losses.
Loss = Literal["linear", "soft_l1", "huber", "cauchy", "arctan"]
LOSSES: tuple[str, ...] = get_args(Loss)


@dataclass(frozen=True)
class RefineSettings:
    """``samples_per_rod`` K of the residual; ``max_evaluations``: residual evaluations allowed
    to least_squares (its ``max_nfev``); ``fd_step``: finite-difference step as a fraction of
    each gene's bound range; ``tolerance``: least_squares ``ftol``, ``xtol`` and ``gtol``;
    ``loss``: least_squares loss (``"linear"`` for plain least squares); ``loss_scale``: its
    ``f_scale`` relative to the RMS of the starting residual."""

    samples_per_rod: int = 16
    max_evaluations: int = 20
    fd_step: float = 1e-4
    tolerance: float = 1e-8
    loss: Loss = "soft_l1"
    loss_scale: float = 0.05

    def __post_init__(self):
        for name in ("samples_per_rod", "max_evaluations"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        for name in ("fd_step", "tolerance", "loss_scale"):
            value = getattr(self, name)
            if not (np.isfinite(value) and 0 < value < 1):
                raise ValueError(f"{name} must lie in (0, 1), got {value!r}")
        if self.loss not in LOSSES:
            raise ValueError(f"loss must be one of {LOSSES}, got {self.loss!r}")


@dataclass(frozen=True)
class RefineOutcome:
    """Result of :func:`refine`.

    ``genes``/``fitness``: the accepted design (the start when ``accepted`` is False);
    ``candidate_*``: the best design least squares proposed, re-evaluated from scratch (fitness
    +inf and its reason when invalid); ``cost_*``: ``1/2 |r|^2`` (m^3) at the start and at the
    least-squares solution (warm-started, before the loss function); ``iterations``: Jacobian
    evaluations;
    ``n_simulations``: forward simulations run by the refinement.
    """

    start_genes: np.ndarray
    start_fitness: float
    genes: np.ndarray
    fitness: float
    accepted: bool
    candidate_genes: np.ndarray
    candidate_fitness: float
    candidate_reason: str
    cost_start: float
    cost_end: float
    iterations: int
    n_simulations: int
    message: str


def shape_residual(result: SimulationResult, target, samples_per_rod: int) -> np.ndarray:
    """Weighted signed distances (m^1.5) of the simulated rods to ``target`` (module docstring)."""
    net = result.network
    fractions = (np.arange(samples_per_rod) + 0.5) / samples_per_rod
    points, weights = [], []
    for nodes in net.rods:
        rest = net.rest_positions[nodes]
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(rest, axis=0), axis=1))])
        shape = result.positions[nodes]
        points.append(
            np.column_stack([np.interp(fractions * s[-1], s, shape[:, k]) for k in range(3)])
        )
        weights.append(np.full(samples_per_rod, np.sqrt(s[-1] / samples_per_rod)))
    points = np.vstack(points)
    _, distance = target.closest_points(points)
    side = np.sign(points[:, 2] - target.height(points[:, 0], points[:, 1]))
    return np.concatenate(weights) * side * distance


class _Problem:
    """Residuals and their finite-difference Jacobian through warm-started equilibria."""

    def __init__(
        self,
        evaluator: FitnessEvaluator,
        lower,
        upper,
        settings: RefineSettings,
        x0: np.ndarray,
        base: SimulationResult,
        start: np.ndarray,
    ):
        self.evaluator, self.settings = evaluator, settings
        self.lower, self.upper = lower, upper
        self.steps = settings.fd_step * (upper - lower)
        self.anchor = base
        self.n_simulations = 0
        self.best: tuple[float, np.ndarray | None] = (np.inf, None)
        self._last = (x0.tobytes(), base, start)
        self.rejected = np.full(start.size, 10.0 * max(np.sqrt(np.mean(start**2)), 1e-9))

    def solve(
        self, x: np.ndarray, warm: SimulationResult
    ) -> tuple[SimulationResult | None, Evaluation | None]:
        """Warm-started equilibrium of genes ``x`` and its checks (None, check) when rejected
        before a simulation, (None, None) when the genes build no design."""
        ev = self.evaluator
        try:
            design = Design(ev.target, ev.n, x, ev.settings.final_angle_reading)
            rejected = check_design(design, ev.settings)
            if rejected is not None:
                return None, rejected
            self.n_simulations += 1
            result = simulate(design, ev.settings.simulation, warm_start=warm)
        except ValueError:
            return None, None
        return result, check_result(result, ev.settings)

    def residual(self, x: np.ndarray) -> np.ndarray:
        if self._last[0] == x.tobytes():
            return self._last[2]
        result, check = self.solve(x, self.anchor)
        if result is None or check.reason != OK:
            return self.rejected
        r = shape_residual(result, self.evaluator.target, self.settings.samples_per_rod)
        if check.fitness < self.best[0]:
            self.best = (check.fitness, x.copy())
        self._last = (x.tobytes(), result, r)
        return r

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        self.residual(x)
        _, base, r0 = self._last
        self.anchor = base
        columns = [self._column(x, j, base, r0) for j in range(x.size)]
        return np.column_stack(columns)

    def _column(self, x, j: int, base: SimulationResult, r0: np.ndarray) -> np.ndarray:
        forward = x[j] + self.steps[j] <= self.upper[j]
        for sign in (1.0, -1.0) if forward else (-1.0,):
            h = sign * self.steps[j]
            xh = x.copy()
            xh[j] += h
            result, _ = self.solve(xh, base)
            if result is not None and result.converged:
                r = shape_residual(result, self.evaluator.target, self.settings.samples_per_rod)
                return (r - r0) / h
        return np.zeros_like(r0)


def refine(
    evaluator: FitnessEvaluator, genes, lower, upper, settings: RefineSettings | None = None
) -> RefineOutcome:
    """Refine ``genes`` by least squares on the shape residual (module docstring).

    ``evaluator`` supplies the target, rod count and fitness settings, and re-evaluates the
    candidates; ``lower``/``upper`` are the gene bounds.
    """
    settings = settings or RefineSettings()
    x0 = np.array(genes, dtype=float)
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    design = Design(evaluator.target, evaluator.n, x0, evaluator.settings.final_angle_reading)
    base = simulate(design, evaluator.settings.simulation)
    start = check_result(base, evaluator.settings)
    r0 = shape_residual(base, evaluator.target, settings.samples_per_rod)
    cost_start = 0.5 * float(np.sum(r0**2))
    if start.reason != OK:
        logger.info("refinement skipped: the start design is not valid (%s)", start.reason)
        return RefineOutcome(
            x0,
            start.fitness,
            x0,
            start.fitness,
            False,
            x0,
            start.fitness,
            start.reason,
            cost_start,
            cost_start,
            0,
            1,
            "start design is not valid",
        )
    problem = _Problem(evaluator, lower, upper, settings, x0, base, r0)
    solution = least_squares(
        problem.residual,
        x0,
        jac=problem.jacobian,
        bounds=(lower, upper),
        method="trf",
        x_scale=upper - lower,
        loss=settings.loss,
        f_scale=settings.loss_scale * max(np.sqrt(np.mean(r0**2)), 1e-12),
        ftol=settings.tolerance,
        xtol=settings.tolerance,
        gtol=settings.tolerance,
        max_nfev=settings.max_evaluations,
    )
    candidates = [solution.x] + ([problem.best[1]] if problem.best[1] is not None else [])
    before = evaluator.n_simulations
    fitness, reasons, _ = evaluator.evaluate(np.array(candidates))
    k = int(np.argmin(fitness))
    accepted = bool(reasons[k] == OK and fitness[k] <= start.fitness)
    logger.info(
        "refinement %s: start fitness %.5g, candidate %.5g (%s); %d Jacobians; %s",
        "accepted" if accepted else "rejected",
        start.fitness,
        fitness[k],
        reasons[k],
        int(solution.njev or 0),
        solution.message,
    )
    return RefineOutcome(
        start_genes=x0,
        start_fitness=start.fitness,
        genes=candidates[k].copy() if accepted else x0,
        fitness=float(fitness[k]) if accepted else start.fitness,
        accepted=accepted,
        candidate_genes=candidates[k].copy(),
        candidate_fitness=float(fitness[k]),
        candidate_reason=reasons[k],
        cost_start=cost_start,
        cost_end=0.5 * float(np.sum(solution.fun**2)),
        iterations=int(solution.njev or 0),
        n_simulations=1 + problem.n_simulations + evaluator.n_simulations - before,
        message=str(solution.message),
    )

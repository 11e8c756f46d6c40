"""Quasi-static continuation in the actuation parameter (the fast default solver).

The rod ends move from the footprint (``lambda = 0``) to the final boundary (``lambda = 1``)
through a sequence of static equilibria. An upward "gravity-like" body force acts while
``lambda <= bias_fraction`` (the paper applies it during the first 3 s of a 10 s actuation)
so the flat grid buckles upwards; the last equilibrium at ``lambda = 1`` is solved without it,
so the answer does not depend on the bias. Steps adapt: a failed Newton solve halves the step
and retries from the last equilibrium, a quick one lets the next step grow. A secant predictor
extrapolates the free DOFs from the last two equilibria; the first step starts from the last
equilibrium with only the ends moved or, with ``StaticSettings.tangent_predictor``, from its
linear response to the move of the ends.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from gridshell.solvers.linalg import factor_symmetric
from gridshell.solvers.newton import NewtonSettings, minimise
from gridshell.solvers.objective import Potential
from gridshell.solvers.rod_model import RodModel


@dataclass(frozen=True)
class StaticSettings:
    """Continuation settings.

    The first step in lambda is ``first_step``; a step that converges within ``grow_below``
    Newton iterations makes the next one ``growth`` times longer (up to ``max_step``); a
    failed one is halved, at most ``max_cuts`` times in a row. The bias acts for ``lambda <=
    bias_fraction``. Intermediate equilibria are solved to ``path_tolerance_factor`` times the
    final force tolerance; the final, unbiased one to the full tolerance. A solve that needs more
    than ``max_total_iterations`` Newton iterations in all gives up (a design that hard is not worth
    a study's time, and the status says so).

    ``tangent_predictor``: start the first step from the linear response of the pre-loaded
    equilibrium to the move of the ends (one extra factorisation) instead of moving the ends
    alone, which crushes the rod ends at fine resolutions and costs many shifted Newton
    iterations. Off by default: on a multistable design it can end on another equilibrium.
    """

    first_step: float = 0.2
    max_step: float = 1.0
    grow_below: int = 8
    growth: float = 5.0
    max_cuts: int = 8
    path_tolerance_factor: float = 1e4
    max_total_iterations: int = 300
    bias_fraction: float = 0.3
    tangent_predictor: bool = False


@dataclass
class SolveOutcome:
    """What a solver returns: final DOFs and a status that never hides a failure."""

    q: np.ndarray
    converged: bool
    iterations: int
    residual: float
    reason: str
    steps: int
    snapshots: list = field(default_factory=list)  # (time or lambda, positions (N, 3))


def _equilibrium(model: RodModel, guess: np.ndarray, force, newton: NewtonSettings):
    """Newton from ``guess`` (which also fixes the prescribed DOFs): (result, full DOFs)."""
    objective = Potential(model, guess, force)
    result = minimise(objective, objective.start(), newton)
    return result, objective.full(result.q)


def solve_static(
    model: RodModel,
    q0: np.ndarray,
    bias_force: np.ndarray,
    settings: StaticSettings,
    newton: NewtonSettings,
    snapshot_at=(),
) -> SolveOutcome:
    """Follow equilibria from the flat state ``q0`` to the fully actuated one."""
    targets = sorted(set(float(s) for s in snapshot_at))
    snapshots = [(0.0, model.positions(q0).copy())] if 0.0 in targets else []
    q, q_before = q0.copy(), None
    if settings.bias_fraction > 0:  # pre-load: bend the flat grid upwards first
        preload, q_pre = _equilibrium(model, q, bias_force, newton)
        if preload.converged:
            q = q_pre
            model.commit(q)
    # equilibria along the path only guide the next step: solve them to a looser tolerance
    loose = replace(newton, force_tol=newton.force_tol * settings.path_tolerance_factor)
    lam, d_lam, cuts, iterations, steps = 0.0, settings.first_step, 0, 0, 0
    last_d_lam = d_lam  # step that produced q from q_before (read once q_before exists)
    while lam < 1.0:
        d_lam = min(d_lam, 1.0 - lam)
        new_lam = lam + d_lam
        force = bias_force if new_lam <= settings.bias_fraction + 1e-12 else None
        guess = model.with_prescribed(q, new_lam)
        if q_before is None and settings.tangent_predictor:
            guess = _tangent_guess(model, q, guess)
        if q_before is not None:  # secant predictor for the free DOFs
            secant = model.dofs.restrict(q) - model.dofs.restrict(q_before)
            guess = model.dofs.expand(
                model.dofs.restrict(guess) + secant * (d_lam / last_d_lam), guess
            )
        result, q_new = _equilibrium(model, guess, force, loose)
        iterations += result.iterations
        if result.converged and _flipped(model, q, q_new):
            result = replace(result, converged=False, reason="buckled through to the other side")
        if iterations > settings.max_total_iterations:
            return SolveOutcome(
                q,
                False,
                iterations,
                result.residual,
                f"gave up at lambda={lam:.4g}: more than "
                f"{settings.max_total_iterations} Newton iterations",
                steps,
                snapshots,
            )
        if not result.converged:
            cuts += 1
            if cuts > settings.max_cuts:
                return SolveOutcome(
                    q,
                    False,
                    iterations,
                    result.residual,
                    f"continuation stalled at lambda={lam:.4g}: {result.reason}",
                    steps,
                    snapshots,
                )
            d_lam *= 0.5
            continue
        q_before, q = q, q_new
        last_d_lam, lam, cuts, steps = d_lam, new_lam, 0, steps + 1
        model.commit(q)
        snapshots += [
            (t, model.positions(q).copy())
            for t in targets
            if lam - d_lam + 1e-12 < t <= lam + 1e-12
        ]
        if result.iterations <= settings.grow_below:
            d_lam = min(settings.growth * d_lam, settings.max_step)
    final, q = _equilibrium(model, q, None, newton)  # bias off
    model.commit(q)
    return SolveOutcome(
        q,
        final.converged,
        iterations + final.iterations,
        final.residual,
        final.reason,
        steps,
        snapshots,
    )


def solve_from_nearby(model: RodModel, q_start: np.ndarray, newton: NewtonSettings) -> SolveOutcome:
    """Equilibrium at full actuation starting from a nearby equilibrium ``q_start`` (e.g. of a
    slightly different design): one Newton solve, no bias, so it stays on the same branch."""
    result, q = _equilibrium(model, model.with_prescribed(q_start, 1.0), None, newton)
    if result.converged:
        model.commit(q)
    return SolveOutcome(
        q, result.converged, result.iterations, result.residual, result.reason, 1, []
    )


def _tangent_guess(model: RodModel, q: np.ndarray, guess: np.ndarray) -> np.ndarray:
    """``guess`` (``q`` with the prescribed DOFs moved) with the unknowns moved by the linear
    response of the equilibrium ``q``: H_uu du = -H_up dp. Unchanged when H_uu at ``q`` is not
    positive definite (no linear response to follow)."""
    _, _, blocks, assembler = model.solver_evaluate(q, True)
    factor, definite = factor_symmetric(assembler.system(blocks))
    if not definite:
        return guess
    load = assembler.product(blocks, guess - q)
    return model.dofs.expand(model.dofs.restrict(q) - factor.solve(load), guess)


def _flipped(model: RodModel, q_old: np.ndarray, q_new: np.ndarray) -> bool:
    """True when the mean height of the free nodes changed sign: the shell snapped through."""
    z_old = model.positions(q_old)[model.network.free_nodes, 2].mean()
    z_new = model.positions(q_new)[model.network.free_nodes, 2].mean()
    return bool(z_old > 0.0 > z_new or z_old < 0.0 < z_new)

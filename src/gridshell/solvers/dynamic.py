"""Fully implicit Euler dynamics (paper eqs. 14-16), the paper's buckling protocol.

Each time step minimises the incremental potential whose gradient is eq. (14), with Newton's
method on the Jacobian of eq. (16) (masses / dt² + elastic Hessian, plus the damping term). The
rod ends move linearly from the footprint to the final boundary during ``actuation_time``; an
upward body force acts during the first ``bias_time`` seconds; the run lasts ``total_time``.
Then the structure relaxes to rest: implicit steps continue, the time step doubling each step
(an implicit step with dt -> infinity is a static Newton solve), until the static residual is
below tolerance.

An energy term can instead be integrated explicitly (the explicit spring method of Baek et al.,
paper section 3.3): its force at the previous step's state is applied as an external force and
its Jacobian is left out of eq. (16). That scheme is only conditionally stable, so a state in
which a node has left a ball of ``BLOW_UP_FACTOR`` times the size of the flat structure ends the
run as a blow-up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gridshell.solvers.newton import NewtonSettings, minimise
from gridshell.solvers.objective import Inertia, Potential
from gridshell.solvers.rod_model import RodModel
from gridshell.solvers.static import SolveOutcome

BLOW_UP_FACTOR = 10.0
"""A node farther from the origin than this many times the flat structure's extent: blow-up."""


@dataclass(frozen=True)
class DynamicSettings:
    """Time stepping (s); ``damping`` is mass-proportional viscous damping (1/s).

    ``max_dt_cuts``: a step whose Newton solve fails is retried with dt halved at most this many
    times (0 reproduces a fixed-step run that simply fails).
    """

    dt: float = 1e-2
    total_time: float = 12.0
    actuation_time: float = 10.0
    bias_time: float = 3.0
    damping: float = 1.0
    max_dt_cuts: int = 4
    relax_steps: int = 60

    def __post_init__(self):
        if not (self.dt > 0 and self.total_time >= self.actuation_time > 0):
            raise ValueError(
                f"need dt > 0 and total_time >= actuation_time > 0, got dt={self.dt},"
                f" total_time={self.total_time}, actuation_time={self.actuation_time}"
            )


def solve_dynamic(
    model: RodModel,
    q0: np.ndarray,
    bias_force: np.ndarray,
    settings: DynamicSettings,
    newton: NewtonSettings,
    snapshot_at=(),
    explicit=None,
) -> SolveOutcome:
    """Run the actuation in time from the flat state ``q0`` at rest, then relax to rest.

    ``explicit``: a term kept out of ``model`` with a ``force(q)`` method (N), integrated
    explicitly: every step (and relaxation step) applies its force at the previous step's state.
    For spring joints the model holds no spring Hessian, so its Hessian is block diagonal, one
    block per rod: one Newton solve on it is exactly each rod solved on its own. In the
    relaxation the time step grows, and explicit springs converge there only if they are softer
    than the rods they join (the static limit is a Jacobi iteration on the joint forces).
    """
    mass = model.lumped_mass()
    limit = BLOW_UP_FACTOR * np.abs(model.positions(q0)).max()
    targets = sorted(set(float(s) for s in snapshot_at))
    snapshots = [(0.0, model.positions(q0).copy())] if 0.0 in targets else []
    q, v, t, iterations, steps = q0.copy(), np.zeros_like(q0), 0.0, 0, 0
    while t < settings.total_time - 1e-12:
        dt = min(settings.dt, settings.total_time - t)
        lagged = _explicit_force(explicit, q)
        for _ in range(settings.max_dt_cuts + 1):
            bias = bias_force if t + dt <= settings.bias_time + 1e-12 else None
            force = _total(bias, lagged)
            result, q_new = _step(model, q, v, t + dt, dt, mass, force, settings, newton)
            iterations += result.iterations
            if result.converged:
                break
            dt *= 0.5
        else:
            return SolveOutcome(
                q,
                False,
                iterations,
                result.residual,
                f"time step failed at t={t:.4g} s: {result.reason}",
                steps,
                snapshots,
            )
        if explicit is not None and _escaped(model, q_new, limit):
            return _blow_up(q, iterations, result, steps, snapshots, f"at t={t:.4g} s", limit)
        v, q, t, steps = (q_new - q) / dt, q_new, t + dt, steps + 1
        model.commit(q)
        snapshots += [(s, model.positions(q).copy()) for s in targets if t - dt < s <= t + 1e-9]
    return _relax(
        model, q, v, mass, settings, newton, iterations, steps, snapshots, explicit, limit
    )


def _explicit_force(explicit, q: np.ndarray) -> np.ndarray | None:
    """Force (N) of the explicit term at ``q``, or None without one."""
    return None if explicit is None else explicit.force(q)


def _total(*forces) -> np.ndarray | None:
    """Sum of the generalised forces that are given (None when none is)."""
    given = [f for f in forces if f is not None]
    return sum(given) if given else None


def _escaped(model, q: np.ndarray, limit: float) -> bool:
    """True when a node of ``q`` lies farther than ``limit`` (m) along an axis (or is NaN)."""
    x = model.positions(q)
    return not bool(np.all(np.abs(x) <= limit))


def _blow_up(q, iterations, result, steps, snapshots, when: str, limit: float) -> SolveOutcome:
    """Failed outcome at the last good state ``q`` after an explicit blow-up ``when``."""
    return SolveOutcome(
        q,
        False,
        iterations,
        result.residual,
        f"blow-up {when}: the explicit force drove a node beyond {limit:.3g} m",
        steps,
        snapshots,
    )


def _step(model, q, v, t_new, dt, mass, force, settings: DynamicSettings, newton: NewtonSettings):
    """One implicit Euler step to time ``t_new``; returns (Newton result, full DOFs)."""
    fraction = min(t_new / settings.actuation_time, 1.0)
    guess = model.with_prescribed(q + dt * v, fraction)
    inertia = Inertia(mass, dt, q + dt * v, q, settings.damping)
    objective = Potential(model, guess, force, inertia)
    result = minimise(objective, objective.start(), newton)
    return result, objective.full(result.q)


def _relax(
    model,
    q,
    v,
    mass,
    settings: DynamicSettings,
    newton: NewtonSettings,
    iterations,
    steps,
    snapshots,
    explicit=None,
    limit=np.inf,
):
    """Implicit steps with a doubling time step until the static residual is converged (the
    residual includes the explicit term's force at the current state)."""
    dt = settings.dt
    residual = np.inf
    for _ in range(settings.relax_steps):
        dt *= 2.0
        result, q_new = _step(
            model,
            q,
            v,
            settings.total_time,
            dt,
            mass,
            _explicit_force(explicit, q),
            settings,
            newton,
        )
        iterations += result.iterations
        if not result.converged:
            dt *= 0.25
            continue
        if explicit is not None and _escaped(model, q_new, limit):
            return _blow_up(q, iterations, result, steps, snapshots, "while relaxing", limit)
        v, q, steps = (q_new - q) / dt, q_new, steps + 1
        model.commit(q)
        objective = Potential(model, q, _explicit_force(explicit, q))
        _, grad, _ = objective(objective.start(), False)
        residual = float(np.max(np.abs(grad))) if grad.size else 0.0
        if residual <= newton.force_tol:
            return SolveOutcome(q, True, iterations, residual, "converged", steps, snapshots)
    return SolveOutcome(
        q,
        False,
        iterations,
        residual,
        f"not at rest after {settings.relax_steps} relaxation steps",
        steps,
        snapshots,
    )

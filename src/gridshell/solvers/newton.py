"""Damped Newton minimisation of a smooth merit function on the free DOFs.

Both solvers reduce each step to minimising a merit function: the total potential energy
(quasi-static) or the incremental potential of implicit Euler (dynamic; its gradient is the
residual of eq. 14). A Newton step costs one Cholesky factorisation of the Hessian, which
also tells whether it is positive definite. Near a buckling point the Hessian is indefinite and
the Newton step (pivoted LU) may point uphill; then the smallest diagonal shift ``mu * I`` of a
tenfold-growing sequence that makes it positive definite is added (found by bisection), so
iterates slide off the unstable flat state instead of converging to it. A backtracking line
search (Armijo) keeps every accepted iterate finite and lower in energy.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit

from gridshell.solvers.linalg import (
    factor_symmetric,
    first_definite_shift,
    negative_curvature_direction,
    solve_pivoted,
)

# (q_free, want_hessian) -> (merit, gradient on free DOFs, Hessian on free DOFs or None); the
# Hessian may come as a function of no arguments that assembles it, called only when needed
Objective = Callable[[np.ndarray, bool], tuple[float, np.ndarray, object]]


@dataclass(frozen=True)
class NewtonSettings:
    """Convergence and safeguard settings.

    ``force_tol``: converged when the largest free residual force is below it (N);
    ``max_iterations`` per solve; ``max_shift_tries``: attempts of the diagonal shift;
    ``reuse_ratio``: keep the factorisation while each iteration shrinks the residual by
    more than this factor (0 disables reuse: plain Newton); ``escape_saddles``: see
    :func:`_descent_step`.
    """

    force_tol: float = 1e-6
    max_iterations: int = 50
    max_shift_tries: int = 12
    armijo: float = 1e-4
    min_step: float = 1e-6
    reuse_ratio: float = 0.05
    escape_saddles: bool = False


@dataclass(frozen=True)
class NewtonResult:
    q: np.ndarray
    converged: bool
    iterations: int
    residual: float
    reason: str
    shifted: int = 0


def _descent_step(H, g: np.ndarray, q: np.ndarray, settings: NewtonSettings):
    """Newton step, with two safeguards for an indefinite H (past a buckling point):

    - default: take the Newton step if it still goes downhill, else shift H by mu I until
      positive definite (cheap, and follows a loading path well, but may end on a saddle);
    - ``settings.escape_saddles``: never take the indefinite Newton step (it heads for the
      saddle); shift from the curvature seen along a direction v of negative curvature and add
      a step along v, at least 1e-4 of the largest DOF, so iterates leave a saddle even where
      the gradient vanishes.

    A positive definite H costs one factorisation, reused for the step.

    Returns (step or None, number of shifts, reusable factor of the unshifted H or None)."""
    factor, definite = factor_symmetric(H)
    if definite:
        return factor.solve(-g), 0, factor
    v = None
    if settings.escape_saddles:
        v = negative_curvature_direction(H)
        if v is None or not np.all(np.isfinite(v)) or not np.any(v):
            return None, 0, None
        v = v / np.abs(v).max()
        v = -v if g @ v > 0 else v
        mu, growth = 2.0 * abs(v @ (H @ v)) / (v @ v), 4.0
    else:
        d = solve_pivoted(H, -g)  # pivoting keeps the indefinite solve accurate
        if d is not None and g @ d < 0.0:
            return d, 0, None
        diag = np.abs(H.diagonal())
        mu, growth = 1e-6 * (diag.mean() if diag.size and diag.mean() > 0 else 1.0), 10.0
    tries, factor = first_definite_shift(H, mu, growth, settings.max_shift_tries)
    if factor is None:
        return None, tries, None
    d = factor.solve(-g)
    if v is not None:
        d = d + max(np.abs(d).max(), 1e-4 * (1.0 + np.abs(q).max())) * v
    return d, tries, None


def _line_search(objective: Objective, q, phi, g, d, residual, settings: NewtonSettings):
    """Backtracking (Armijo) along d; returns (q, phi, g, H or None, largest |g|) of the
    accepted point or None. The full step, usually accepted, is evaluated with its Hessian so
    the next Newton iteration need not evaluate the same point again."""
    slope = float(g @ d)
    alpha = 1.0
    while alpha >= settings.min_step:
        trial = q + alpha * d
        phi_t, g_t, H_t = objective(trial, alpha == 1.0)
        size = _largest(g_t)  # NaN or inf unless all of g_t is finite
        if np.isfinite(phi_t) and math.isfinite(size):
            armijo = phi_t <= phi + settings.armijo * alpha * slope
            # at round-off level the energy stalls: accept when the residual still drops
            stalled = abs(phi_t - phi) <= 1e-12 * max(1.0, abs(phi)) and size < residual
            if armijo or stalled:
                return trial, phi_t, g_t, H_t, size
        alpha *= 0.5
    return None


@njit(cache=True)
def _largest(g: np.ndarray) -> float:
    """max |g| (0 for an empty g); NaN when g has a NaN."""
    largest = 0.0
    for value in g:
        size = abs(value)
        if not size <= largest:  # larger, or NaN
            if size != size:
                return size
            largest = size
    return largest


def minimise(objective: Objective, q0: np.ndarray, settings: NewtonSettings) -> NewtonResult:
    """Newton iterations with descent safeguard and line search from ``q0`` (free DOFs).

    When the previous iteration cut the residual by more than ``1 / settings.reuse_ratio``,
    the last factorisation is reused (a chord step: no factorisation); otherwise the Hessian is
    refactorised."""
    q = np.array(q0, dtype=float)
    phi, g, H = objective(q, True)
    residual = _largest(g)
    if not (np.isfinite(phi) and math.isfinite(residual)):
        return NewtonResult(q, False, 0, np.inf, "non-finite energy at the starting point")
    shifted, lu, previous = 0, None, np.inf
    for it in range(settings.max_iterations + 1):
        if residual <= settings.force_tol:
            return NewtonResult(q, True, it, residual, "converged", shifted)
        if it == settings.max_iterations:
            break
        ratio = residual / previous
        d = lu.solve(-g) if (lu is not None and ratio < settings.reuse_ratio) else None
        if d is None or not g @ d < 0.0:
            if H is None:
                _, _, H = objective(q, True)
            d, tries, lu = _descent_step(H() if callable(H) else H, g, q, settings)
            shifted += tries > 0
        if d is None:
            return NewtonResult(q, False, it, residual, "no descent direction", shifted)
        if _largest(d) <= 1e-13 * (1.0 + _largest(q)):
            return NewtonResult(
                q, True, it, residual, "converged (step at round-off level)", shifted
            )
        accepted = _line_search(objective, q, phi, g, d, residual, settings)
        if accepted is None:
            return NewtonResult(q, False, it, residual, "line search failed", shifted)
        previous = residual
        q, phi, g, H, residual = accepted
    return NewtonResult(
        q,
        False,
        settings.max_iterations,
        residual,
        f"not converged in {settings.max_iterations} iterations",
        shifted,
    )

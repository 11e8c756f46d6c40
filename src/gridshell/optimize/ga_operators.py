"""The operators of one GA generation, as MATLAB ``ga`` defines them (see
:mod:`gridshell.optimize.ga` for the algorithm): rank scaling, stochastic uniform selection,
heuristic crossover, adaptive feasible mutation, the stall test and the mutation step size."""

from __future__ import annotations

import math
from typing import Literal, get_args

import numpy as np

#: MATLAB's ``StallTest`` options (module docstring, "Stopping").
StallTest = Literal["average_change", "geometric_weighted"]
STALL_TESTS: tuple[str, ...] = get_args(StallTest)
MIN_STEP = math.sqrt(np.finfo(float).eps)
MAX_STEP = 1.0


def rank_expectation(scores: np.ndarray, n_parents: int) -> np.ndarray:
    """Rank scaling: expectation ``1/sqrt(rank)``, summing to ``n_parents`` (+inf ranks last)."""
    order = np.argsort(scores, kind="stable")
    expectation = np.empty(len(scores))
    expectation[order] = 1.0 / np.sqrt(np.arange(1, len(scores) + 1))
    return expectation * (n_parents / expectation.sum())


def stochastic_uniform(
    expectation: np.ndarray, n_parents: int, rng: np.random.Generator
) -> np.ndarray:
    """Indices of ``n_parents`` parents: equally spaced pointers from one random offset."""
    wheel = np.cumsum(expectation) / n_parents
    pointers = (rng.random() + np.arange(n_parents)) / n_parents
    return np.minimum(np.searchsorted(wheel, pointers, side="right"), len(expectation) - 1)


def heuristic_crossover(
    a: np.ndarray,
    b: np.ndarray,
    score_a: np.ndarray,
    score_b: np.ndarray,
    ratio: float,
    lower: np.ndarray,
    upper: np.ndarray,
    rng: np.random.Generator,
) -> np.ndarray:
    """Children ``p2 + ratio (p1 - p2)``, ``p1`` the better parent of each row pair; a child
    outside the bounds becomes ``alpha p1 + (1 - alpha) p2``, ``alpha ~ U(0, 1)``."""
    a_better = (score_a < score_b)[:, None]
    better = np.where(a_better, a, b)
    worse = np.where(a_better, b, a)
    children = worse + ratio * (better - worse)
    outside = np.any((children < lower) | (children > upper), axis=1)
    alpha = rng.random(np.count_nonzero(outside))[:, None]
    children[outside] = alpha * better[outside] + (1.0 - alpha) * worse[outside]
    return children


def adaptive_feasible_mutation(
    parents: np.ndarray,
    step: float,
    lower: np.ndarray,
    upper: np.ndarray,
    rng: np.random.Generator,
) -> np.ndarray:
    """One feasible mutation child per parent row (see the module docstring, step 6)."""
    span = upper - lower
    u = (parents - lower) / span
    poll = 1.0 / math.sqrt(step)
    directions = np.concatenate(
        [_mads_basis(u.shape[0], u.shape[1], poll, rng), _tangent_cone(u, poll, math.sqrt(step))],
        axis=2,
    )
    valid = np.any(directions != 0.0, axis=1)
    t_max = _longest_feasible_steps(u, directions)
    keys = np.where(valid, rng.random(valid.shape), np.inf)
    full = valid & (t_max >= step)
    first_full = np.argmin(np.where(full, keys, np.inf), axis=1)
    longest = np.argmax(np.where(valid, t_max, -1.0), axis=1)
    has_full = np.any(full, axis=1)
    choice = np.where(has_full, first_full, longest)
    rows = np.arange(u.shape[0])
    t = np.where(has_full, step, _halved_step(step, t_max[rows, choice]))
    child = np.clip(u + t[:, None] * directions[rows, :, choice], 0.0, 1.0)
    return lower + child * span


def _mads_basis(m: int, d: int, poll: float, rng: np.random.Generator) -> np.ndarray:
    """``m`` random LTMADS positive spanning sets ``[B, -B]`` as columns, shape ``(m, d, 2d)``."""
    reach = math.ceil(poll) - 1
    basis = np.tril(rng.integers(-reach, reach + 1, size=(m, d, d)), k=-1).astype(float)
    signs = 2.0 * rng.integers(0, 2, size=(m, d)) - 1.0
    basis[:, np.arange(d), np.arange(d)] = poll * signs
    perm = np.argsort(rng.random((m, d)), axis=1)
    basis = np.take_along_axis(basis, perm[:, :, None], axis=1)
    basis = np.take_along_axis(basis, perm[:, None, :], axis=2)
    return np.concatenate([basis, -basis], axis=2)


def _tangent_cone(u: np.ndarray, poll: float, tol: float) -> np.ndarray:
    """Inward coordinate directions for genes within ``tol`` of a bound, zero columns otherwise."""
    m, d = u.shape
    inward = np.where(u <= 0.5, 1.0, -1.0) * (np.minimum(u, 1.0 - u) <= tol)
    cone = np.zeros((m, d, d))
    cone[:, np.arange(d), np.arange(d)] = poll * inward
    return cone


def _longest_feasible_steps(u: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Largest ``t >= 0`` with ``u + t d`` in [0, 1]^d, per row and direction column."""
    with np.errstate(divide="ignore", invalid="ignore"):
        room = np.where(directions > 0, 1.0 - u[:, :, None], u[:, :, None])
        ratio = np.where(directions != 0, room / np.abs(directions), np.inf)
    return np.min(ratio, axis=1)


def _halved_step(step: float, t_max: np.ndarray) -> np.ndarray:
    """``step / 2^k`` for the smallest ``k`` with the result ``<= t_max`` (0 where t_max = 0)."""
    with np.errstate(divide="ignore"):
        k = np.ceil(np.log2(step / np.maximum(t_max, np.finfo(float).tiny)))
    t = step * np.exp2(-np.maximum(k, 0.0))
    t = np.where(t > t_max, 0.5 * t, t)
    return np.where(t_max > 0, t, 0.0)


def stall_change(best: np.ndarray, window: int, test: StallTest) -> float:
    """MATLAB's change measure of the per-generation best ``best[k] = B_{k+1}`` (generations
    1..G); +inf while ``G <= window`` or the window holds a non-finite best."""
    if len(best) <= window:
        return np.inf
    if test == "average_change":
        recent = best[-window:]
        if not np.all(np.isfinite(recent)):
            return np.inf
        return abs(recent[0] - recent[-1]) / (window * max(1.0, abs(recent[-1])))
    recent = best[-window - 1 :]
    if not np.all(np.isfinite(recent)):
        return np.inf
    weights = 0.5 ** np.arange(window - 1, -1, -1)
    relative = np.abs(np.diff(recent)) / (np.abs(recent[:-1]) + 1.0)
    return float(np.sum(weights * relative) / window)


def next_step_size(step: float, generation: int, best: np.ndarray) -> float:
    """Mutation step for producing ``generation`` from the bests ``best[k]`` of generations
    ``0..generation-1``: 1 for generations 1 and 2, then x4 after an improvement, /4 otherwise."""
    if generation <= 2:
        return MAX_STEP
    if best[generation - 1] < best[generation - 2]:
        return min(MAX_STEP, 4.0 * step)
    return max(MIN_STEP, step / 4.0)


# --- the optimiser ------------------------------------------------------------------------

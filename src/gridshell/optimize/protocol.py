"""What every ask/tell optimiser shares: input validation, its stop state and generation
counter, and restoring from a saved state.

Subclasses set ``self._stop_reason`` (None while running) and ``self._generation`` (index of
the last told generation, the initial population being 0, -1 before any).
"""

from __future__ import annotations

import numpy as np


def is_int(value) -> bool:
    """A true integer (numpy integers included, booleans excluded)."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def validate_bounds(lower, upper) -> tuple[np.ndarray, np.ndarray]:
    """Return the bounds as float arrays; they must be finite 1-D with ``lower < upper``."""
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    if lo.ndim != 1 or lo.shape != hi.shape or lo.size == 0:
        raise ValueError(
            f"bounds must be 1-D arrays of equal length, got shapes {lo.shape} and {hi.shape}"
        )
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise ValueError(f"bounds must be finite, got lower={lo.tolist()} upper={hi.tolist()}")
    bad = np.flatnonzero(lo >= hi)
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"lower must be < upper, gene {i}: lower={lo[i]} upper={hi[i]}")
    return lo, hi


def validate_initial(initial, lower: np.ndarray, upper: np.ndarray) -> np.ndarray | None:
    """Return initial chromosome(s) as an ``(m, d)`` array inside the bounds, or None."""
    if initial is None:
        return None
    x = np.atleast_2d(np.asarray(initial, dtype=float))
    if x.ndim != 2 or x.shape[1] != lower.size or x.shape[0] == 0:
        raise ValueError(
            f"initial must have shape ({lower.size},) or (m, {lower.size}), got {np.shape(initial)}"
        )
    if not np.all(np.isfinite(x)):
        raise ValueError(f"initial must be finite, got {x.tolist()}")
    outside = np.argwhere((x < lower) | (x > upper))
    if outside.size:
        row, gene = (int(v) for v in outside[0])
        raise ValueError(
            f"initial chromosome {row} is outside the bounds at gene {gene}: {x[row, gene]} "
            f"not in [{lower[gene]}, {upper[gene]}]"
        )
    return x


def validate_seed(seed) -> int:
    """The seed must be a non-negative integer (every run is reproducible)."""
    if not is_int(seed) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)


def validate_scores(scores, count: int) -> np.ndarray:
    """Fitness values of one generation: NaN counts as infeasible (+inf); -inf is rejected."""
    f = np.asarray(scores, dtype=float)
    if f.shape != (count,):
        raise ValueError(f"expected {count} fitness values, got shape {f.shape}")
    if np.any(f == -np.inf):
        raise ValueError(f"fitness -inf is not allowed (index {int(np.argmin(f))})")
    return np.where(np.isnan(f), np.inf, f)


def restore_generator(state: dict) -> np.random.Generator:
    """A numpy Generator from its ``bit_generator.state`` dict."""
    bit_generator = getattr(np.random, state["bit_generator"])()
    bit_generator.state = state
    return np.random.Generator(bit_generator)


class AskTellOptimiser:
    """Stop state and generation counter of an ask/tell optimiser."""

    _stop_reason: str | None = None
    _generation: int = -1

    @property
    def stopped(self) -> bool:
        return self._stop_reason is not None

    @property
    def stop_reason(self) -> str | None:
        return self._stop_reason

    @property
    def generation(self) -> int:
        """Index of the last told generation (initial population = 0; -1 before any)."""
        return self._generation

    @classmethod
    def _restored(cls, state: dict, settings_type):
        """A new instance carrying the bounds, settings and seed of a saved ``state`` (the
        start of every ``from_state``)."""
        if state.get("optimizer") != cls.__name__:
            raise ValueError(f"state is for {state.get('optimizer')!r}, not {cls.__name__}")
        opt = cls.__new__(cls)
        opt.lower, opt.upper = validate_bounds(state["lower"], state["upper"])
        opt.settings = settings_type(**state["settings"])
        opt.seed = validate_seed(state["seed"])
        return opt

    def _require_running(self) -> None:
        if self.stopped:
            raise RuntimeError(f"optimiser has stopped ({self._stop_reason})")

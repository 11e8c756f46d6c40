"""CMA-ES (the ``cma`` package) behind the same ask/tell protocol as the genetic algorithm.

- **Scaling.** Genes are mapped to ``u = (x - lower) / (upper - lower)`` in [0, 1]; cma runs on
  ``u`` with ``bounds=[0, 1]`` and its default ``BoundTransform`` handling, so every asked point
  is inside the box. ``x0`` is the scaled initial chromosome (the box centre without one; the
  first of several) and ``sigma0`` is in scaled units (0.25: a quarter of every gene's range).
  Every initial chromosome is scored in the first generation (cma's ``inject``), so a second
  one, e.g. a valid local optimum (:mod:`gridshell.optimize.local`), ranks there and pulls the
  first update towards it while the search still spreads from ``x0``.
- **Randomness.** cma's ``seed`` option seeds numpy's *global* generator, so it is left unused
  (``nan``); instead cma's ``randn`` option draws from the optimiser's own
  ``numpy.random.default_rng(seed)``. Any integer seed, 0 included, gives a reproducible run,
  and the global numpy state is never touched.
- **Infeasible designs.** cma ranks finite values only. In ``tell`` an infeasible (+inf or NaN)
  point gets ``worst + 1 + |u - u_best|``: ``worst`` is the largest finite fitness seen so far
  (0 before any), ``u_best`` the scaled best feasible point so far. Every infeasible point thus
  ranks behind every feasible one, and infeasible points nearer the best feasible design rank
  first, which pulls the search back into the feasible region and keeps a generation that is
  entirely infeasible from looking flat to cma (its ``tolflatfitness`` stop). Before any
  feasible point the penalty is the constant 1, so an all-infeasible start ends the current
  run at once through cma's flat-fitness tests (``tolfun`` or ``tolflatfitness``) and
  triggers a restart: like the paper's GA, CMA-ES wants a feasible initial chromosome.
  ``best_x`` and ``best_f`` are the best of the values told (restarts from ``"best"`` start
  there); told graded penalties (:mod:`gridshell.optimize.evaluation`), that can be a design
  just over a limit, while :func:`gridshell.optimize.run.run_design` takes its final design
  from the history, feasible only.
- **Stopping and restarts (IPOP).** After each generation cma's ``stop()`` is consulted. When it
  fires and restarts remain and the budget is not spent, a new ``CMAEvolutionStrategy`` starts
  from the best point so far (``restart_from="best"``) or the initial point
  (``restart_from="initial"``) with ``sigma0`` and twice the population. ``max_evaluations``
  counts all runs; each run gets the remaining budget as cma's ``maxfevals``, which cma tests
  after whole generations (the total can exceed the budget by less than one population).
  ``stop_reason`` lists the final ``stop()`` conditions as ``key=value`` (``maxfevals`` shown
  as the whole budget) and the restarts done, e.g. ``"tolfun=1e-09 (after 2 restarts)"``.
- **Generations** are counted over all runs, the first population being generation 0, as for
  the genetic algorithm.
"""

from __future__ import annotations

import logging
import math
import pickle
from dataclasses import asdict, dataclass
from typing import Literal, get_args

import cma
import numpy as np

from gridshell.optimize.protocol import (
    AskTellOptimiser,
    is_int,
    validate_bounds,
    validate_initial,
    validate_scores,
    validate_seed,
)

logger = logging.getLogger(__name__)

#: Where an IPOP restart starts: the best point so far or the initial chromosome.
RestartFrom = Literal["best", "initial"]
RESTART_FROM: tuple[str, ...] = get_args(RestartFrom)


def default_population(d: int) -> int:
    """Lambda of the first run for ``d`` genes: twice cma's default ``4 + floor(3 ln d)``. The
    study's landscapes have several basins, and the larger population finds the better one
    more often for the same budget: on the 10-rod Gaussian (6 genes, 1500 evaluations,
    certified at 32 edges per cell) seeds 0-3 end at 0.0044-0.0048 with 18, at 0.0047-0.0105
    with cma's 9."""
    return 2 * (4 + int(3 * math.log(d)))


@dataclass(frozen=True)
class CMAESSettings:
    """CMA-ES parameters.

    ``sigma0``: initial step size in scaled genes, in (0, 1]; ``population_size``: lambda of the
    first run (None: :func:`default_population`), doubled at each restart;
    ``max_evaluations``: budget over all runs; ``restarts``: IPOP restarts after the first run;
    ``tolfun``, ``tolx``: cma's termination tolerances (``tolx`` in scaled genes);
    ``restart_from``: ``"best"`` or ``"initial"``. The defaults are engineering choices.
    """

    sigma0: float = 0.25
    population_size: int | None = None
    max_evaluations: int = 5000
    restarts: int = 2
    tolfun: float = 1e-9
    tolx: float = 1e-8
    restart_from: RestartFrom = "best"

    def __post_init__(self):
        if not (np.isfinite(self.sigma0) and 0 < self.sigma0 <= 1):
            raise ValueError(f"sigma0 must be in (0, 1] (scaled genes), got {self.sigma0!r}")
        if self.population_size is not None and (
            not is_int(self.population_size) or self.population_size < 2
        ):
            raise ValueError(
                f"population_size must be None or an integer >= 2, got {self.population_size!r}"
            )
        if not is_int(self.max_evaluations) or self.max_evaluations < 1:
            raise ValueError(
                f"max_evaluations must be a positive integer, got {self.max_evaluations!r}"
            )
        if not is_int(self.restarts) or self.restarts < 0:
            raise ValueError(f"restarts must be a non-negative integer, got {self.restarts!r}")
        for name in ("tolfun", "tolx"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
        if self.restart_from not in RESTART_FROM:
            raise ValueError(
                f"restart_from must be one of {RESTART_FROM}, got {self.restart_from!r}"
            )


class _StandardNormal:
    """cma's ``randn(lam, N)`` drawn from an owned Generator (picklable with the strategy)."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


class CMAES(AskTellOptimiser):
    """CMA-ES with IPOP restarts as an ask/tell state machine over whole generations.

    ``lower``, ``upper``: finite gene bounds; ``settings``: :class:`CMAESSettings`; ``seed``:
    non-negative integer; ``initial``: one chromosome ``(d,)`` or several ``(m, d)``, the first
    used as ``x0`` and all scored in the first generation, or None for the centre of the box.
    """

    def __init__(self, lower, upper, settings: CMAESSettings, seed: int, initial=None):
        if not isinstance(settings, CMAESSettings):
            raise ValueError(f"settings must be a CMAESSettings, got {type(settings).__name__}")
        self.lower, self.upper = validate_bounds(lower, upper)
        self.settings = settings
        self.seed = validate_seed(seed)
        start = validate_initial(initial, self.lower, self.upper)
        d = self.lower.size
        self._population_size = settings.population_size or default_population(d)
        if start is not None and start.shape[0] > self._population_size:
            raise ValueError(
                f"{start.shape[0]} initial chromosomes exceed the population of "
                f"{self._population_size}"
            )
        self._x0 = np.full(d, 0.5) if start is None else self._scale(start[0])
        self._also = [] if start is None else [self._scale(x) for x in start[1:]]
        self._randn = _StandardNormal(self.seed)
        self._generation = -1
        self._evaluations = 0
        self._restarts_done = 0
        self._best_u: np.ndarray | None = None
        self._best_f = np.inf
        self._worst_finite = -np.inf
        self._stop_reason: str | None = None
        self._es = self._new_strategy(self._x0)
        self._pending = self._sample()

    # public protocol

    @property
    def evaluations(self) -> int:
        """Fitness values told so far, over all runs."""
        return self._evaluations

    @property
    def population_size(self) -> int:
        """Population of the current run (doubles at each restart)."""
        return self._population_size

    @property
    def restarts_done(self) -> int:
        return self._restarts_done

    @property
    def best_x(self) -> np.ndarray | None:
        return None if self._best_u is None else self._unscale(self._best_u)

    @property
    def best_f(self) -> float:
        return self._best_f

    def ask(self) -> np.ndarray:
        """The points to evaluate next, ``(population_size, d)``, inside the bounds."""
        self._require_running()
        return self._unscale(self._pending)

    def tell(self, scores) -> None:
        """Pass the fitness of the asked points to cma, then stop, restart or sample again."""
        self._require_running()
        f = validate_scores(scores, self._pending.shape[0])
        self._record(f)
        self._es.tell(list(self._pending), list(self._penalised(f)))
        self._generation += 1
        self._evaluations += f.size
        logger.debug(
            "CMA-ES generation %d: best %.5g, step %.3g (scaled genes), %d evaluations",
            self._generation,
            self._best_f,
            self._es.sigma,
            self._evaluations,
        )
        self._after_generation()
        if not self.stopped:
            self._pending = self._sample()

    # persistence

    def get_state(self) -> dict:
        """Picklable snapshot (the cma strategy pickled, with its random generator)."""
        return {
            "optimizer": type(self).__name__,
            "lower": self.lower.copy(),
            "upper": self.upper.copy(),
            "settings": asdict(self.settings),
            "seed": self.seed,
            "strategy": pickle.dumps(self._es),
            "x0": self._x0.copy(),
            "pending": None if self._pending is None else self._pending.copy(),
            "generation": self._generation,
            "evaluations": self._evaluations,
            "restarts_done": self._restarts_done,
            "population_size": self._population_size,
            "best_u": None if self._best_u is None else self._best_u.copy(),
            "best_f": self._best_f,
            "worst_finite": self._worst_finite,
            "stop_reason": self._stop_reason,
        }

    @classmethod
    def from_state(cls, state: dict) -> CMAES:
        """Rebuild an optimiser from :meth:`get_state`."""
        opt = cls._restored(state, CMAESSettings)
        opt._es = pickle.loads(state["strategy"])
        opt._randn = opt._es.opts["randn"]
        opt._x0 = np.array(state["x0"], dtype=float)
        opt._also = []  # injected into the first run only, which has begun
        opt._pending = None if state["pending"] is None else np.array(state["pending"])
        opt._generation = int(state["generation"])
        opt._evaluations = int(state["evaluations"])
        opt._restarts_done = int(state["restarts_done"])
        opt._population_size = int(state["population_size"])
        opt._best_u = None if state["best_u"] is None else np.array(state["best_u"], dtype=float)
        opt._best_f = float(state["best_f"])
        opt._worst_finite = float(state["worst_finite"])
        opt._stop_reason = state["stop_reason"]
        return opt

    # internals

    def _scale(self, x: np.ndarray) -> np.ndarray:
        return np.clip((x - self.lower) / (self.upper - self.lower), 0.0, 1.0)

    def _unscale(self, u: np.ndarray) -> np.ndarray:
        return np.clip(self.lower + u * (self.upper - self.lower), self.lower, self.upper)

    def _new_strategy(self, x0: np.ndarray) -> cma.CMAEvolutionStrategy:
        options = {
            "bounds": [0.0, 1.0],
            "popsize": self._population_size,
            "maxfevals": self.settings.max_evaluations - self._evaluations,
            "tolfun": self.settings.tolfun,
            "tolx": self.settings.tolx,
            "randn": self._randn,
            "seed": np.nan,
            "verbose": -9,
            "verb_disp": 0,
            "verb_log": 0,
        }
        strategy = cma.CMAEvolutionStrategy(x0, self.settings.sigma0, options)
        first = self._generation < 0  # the first run: the other initial chromosomes too
        strategy.inject([x0, *(self._also if first else [])], force=True)  # scored at once
        return strategy

    def _sample(self) -> np.ndarray:
        return np.array(self._es.ask(), dtype=float)

    def _record(self, f: np.ndarray) -> None:
        finite = np.isfinite(f)
        if np.any(finite):
            self._worst_finite = max(self._worst_finite, float(np.max(f[finite])))
        i = int(np.argmin(f))
        if f[i] < self._best_f:
            self._best_u, self._best_f = self._pending[i].copy(), float(f[i])

    def _penalised(self, f: np.ndarray) -> np.ndarray:
        """Finite stand-ins for infeasible values (see the module docstring)."""
        if self._best_u is None:
            return np.where(np.isfinite(f), f, 1.0)
        distance = np.linalg.norm(self._pending - self._best_u, axis=1)
        return np.where(np.isfinite(f), f, self._worst_finite + 1.0 + distance)

    def _after_generation(self) -> None:
        conditions = dict(self._es.stop())
        if not conditions:
            return
        budget_left = self._evaluations < self.settings.max_evaluations
        if (
            budget_left
            and "maxfevals" not in conditions
            and (self._restarts_done < self.settings.restarts)
        ):
            self._restart(_conditions_text(conditions))
            return
        if "maxfevals" in conditions:
            conditions["maxfevals"] = self.settings.max_evaluations
        self._stop_reason = f"{_conditions_text(conditions)} (after {self._restarts_done} restarts)"
        self._pending = None

    def _restart(self, why: str) -> None:
        self._restarts_done += 1
        self._population_size *= 2
        use_best = self.settings.restart_from == "best" and self._best_u is not None
        logger.info(
            "CMA-ES restart %d of %d after generation %d (%s): population %d, from the %s point",
            self._restarts_done,
            self.settings.restarts,
            self._generation,
            why,
            self._population_size,
            "best" if use_best else "initial",
        )
        self._es = self._new_strategy(self._best_u if use_best else self._x0)


def _conditions_text(conditions: dict) -> str:
    """cma's ``stop()`` conditions as ``key=value`` items joined by ``"; "``."""
    return "; ".join(f"{key}={value}" for key, value in conditions.items())

"""Genetic algorithm following MATLAB ``ga`` with the paper's settings (section 4.2, Table 1).

Genes are real numbers in box bounds; the fitness is minimised and is ``+inf`` for infeasible
designs. One generation turns the scored population ``P_g`` into ``P_{g+1}``:

1. **Elites.** ``EliteCount = ceil(elite_fraction * N)`` best individuals by raw score are copied
   unchanged to the front of ``P_{g+1}`` (MATLAB's default ``ceil(0.05 N)``: 25 of 500).
2. **Child counts.** Of the ``N - EliteCount`` other children,
   ``round(crossover_fraction * (N - EliteCount))`` come from crossover and the rest from mutation
   (309 and 166 for the paper). MATLAB has no mutation-fraction option: the paper's
   ``r_mu = 0.3`` is this remainder. ``2 * crossover + mutation`` parents are selected.
3. **Rank fitness scaling** (``fitscalingrank``). The individual of rank ``r`` (1 = best, ties in
   population order, ``+inf`` last) gets the expectation ``1 / sqrt(r)``, scaled so that the
   expectations sum to the number of parents.
4. **Stochastic uniform selection** (``selectionstochunif``). The expectations are laid out on a
   line of length ``n_parents``; one offset ``u ~ U(0, 1)`` places the pointers ``u, u + 1, ...``
   and each pointer selects the individual under it, so individual ``i`` is selected
   ``floor(e_i)`` or ``ceil(e_i)`` times. The parent list is then shuffled (as MATLAB's
   ``stepGA`` does); consecutive pairs feed the crossover, the rest the mutation.
5. **Heuristic crossover** (``crossoverheuristic``). For the pair (``a``, ``b``) the better parent
   ``p1`` is ``a`` if ``f(a) < f(b)``, else ``b``; the child is ``p2 + R (p1 - p2)`` with
   ``R = crossover_ratio`` (1.4: beyond the better parent, away from the worse). A child outside
   the bounds is replaced by ``alpha p1 + (1 - alpha) p2`` with ``alpha ~ U(0, 1)``, a point of
   the segment between two feasible parents, hence feasible (MATLAB's repair for bounded
   problems).
6. **Adaptive feasible mutation** (modelled on ``mutationadaptfeasible``). Each mutation child is
   ``x + t d`` for one direction ``d`` of a pattern-search poll set, built in genes scaled to
   [0, 1] by the bounds:

   - a mesh-adaptive (LTMADS) basis ``B``: lower-triangular, diagonal ``+-1/sqrt(s)``,
     off-diagonal integers strictly inside ``(-1/sqrt(s), 1/sqrt(s))``, rows and columns
     permuted at random, used with its negative as the positive spanning set ``[B, -B]``; the
     step ``s d`` therefore has entries of at most ``sqrt(s)``;
   - the tangent-cone directions ``+-e_i/sqrt(s)`` pointing into the box for genes within
     ``sqrt(s)`` of a bound, so a child can always move away from an active bound.

   The directions are tried in random order and the first whose full step ``t = s`` stays in the
   bounds is taken (MATLAB takes the first feasible direction). When no full step is feasible,
   the direction with the longest feasible step is taken with ``t = s / 2^k``, the largest such
   step that stays in the bounds, so every child is feasible. The step size ``s`` is 1 for
   generations 1 and 2; afterwards it is multiplied by 4 (at most 1) when the best score of the
   last generation improved on the one before, and divided by 4 (at least ``sqrt(eps)``)
   otherwise.
7. **Scores.** The whole population, elites included, is returned by ``ask`` (MATLAB scores the
   elites again; a run costs ``N (generations + 1)`` evaluations). Elite rows are exact copies, so
   a caching evaluation layer may skip them.

**Initial population** (generation 0): the given initial chromosome(s) first; the others are
``initial + N(0, (initial_spread (upper - lower))^2)`` clipped to the bounds (cycling over the
initial rows), or uniform in the bounds when ``initial_spread`` is None or no initial chromosome
is given (MATLAB's default creation).

**Generation count.** The initial population is generation 0, as in MATLAB; ``generation`` is
the index of the last scored generation (-1 before the first ``tell``), and MATLAB's "stopped
after G generations" means ``generation == G`` with ``G + 1`` populations evaluated.

**Stopping** (tested after every scored generation, in MATLAB's order):

- ``generation >= max_generations`` -> ``"max_generations: ..."``;
- stall: with ``B_k`` the best score of generation ``k``, ``W = max_stall_generations`` and
  ``G > W`` (so never before generation ``W + 1``), the run stops when the change measure is
  ``<= function_tolerance``:

  - ``stall_test="average_change"`` (MATLAB's default since R2014a, ``StallTest='averageChange'``):
    ``|B_{G-W+1} - B_G| / (W max(1, |B_G|))``;
  - ``stall_test="geometric_weighted"`` (MATLAB before R2014a, ``'geometricWeighted'``):
    ``(1/W) sum_{i=1..W} 2^-(W-i) |b_{i+1} - b_i| / (|b_i| + 1)`` with ``b_1..b_{W+1}`` =
    ``B_{G-W}..B_G``, the most recent change weighted 1 and older ones by 1/2, 1/4, ...

  A window containing a non-finite best (no feasible individual yet) never stalls, so a run that
  stays infeasible continues to ``max_generations``. MATLAB's separate "no improvement in ``W``
  generations" test is implied by the average-change test for finite scores and is not repeated.

``stop_reason`` starts with the test's name (``max_generations`` or ``stall``) and a colon.

The operators of one generation are in :mod:`gridshell.optimize.ga_operators`.
"""

from __future__ import annotations

import logging
import math
from dataclasses import asdict, dataclass

import numpy as np

from gridshell.optimize.ga_operators import (
    MAX_STEP,
    STALL_TESTS,
    StallTest,
    adaptive_feasible_mutation,
    heuristic_crossover,
    next_step_size,
    rank_expectation,
    stall_change,
    stochastic_uniform,
)
from gridshell.optimize.protocol import (
    AskTellOptimiser,
    is_int,
    restore_generator,
    validate_bounds,
    validate_initial,
    validate_scores,
    validate_seed,
)

logger = logging.getLogger(__name__)


def _round_half_up(value: float) -> int:
    """MATLAB ``round`` for non-negative values (halves go up, not to even)."""
    return math.floor(value + 0.5)


@dataclass(frozen=True)
class GASettings:
    """Parameters of the genetic algorithm (MATLAB ``ga`` option names in brackets).

    ``population_size`` [PopulationSize]; ``elite_fraction`` of it gives [EliteCount] (ceil);
    ``crossover_fraction`` [CrossoverFraction] of the non-elite children; ``crossover_ratio``
    [the ``crossoverheuristic`` ratio]; ``max_generations`` [MaxGenerations];
    ``max_stall_generations`` [MaxStallGenerations]; ``function_tolerance``
    [FunctionTolerance]; ``initial_spread``: standard deviation of the initial population around
    the initial chromosome, as a fraction of ``upper - lower`` (None: uniform in the bounds);
    ``stall_test`` [StallTest]: ``"average_change"`` or ``"geometric_weighted"``.
    """

    population_size: int = 500
    elite_fraction: float = 0.05
    crossover_fraction: float = 0.65
    crossover_ratio: float = 1.4
    max_generations: int = 150
    max_stall_generations: int = 50
    function_tolerance: float = 1e-6
    initial_spread: float | None = 0.05
    stall_test: StallTest = "average_change"

    def __post_init__(self):
        for name in ("population_size", "max_generations", "max_stall_generations"):
            value = getattr(self, name)
            if not is_int(value) or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        if self.population_size < 2:
            raise ValueError(f"population_size must be >= 2, got {self.population_size}")
        _check_fraction("elite_fraction", self.elite_fraction)
        _check_fraction("crossover_fraction", self.crossover_fraction)
        if self.elite_count >= self.population_size:
            raise ValueError(
                f"elite_fraction {self.elite_fraction} leaves no children: EliteCount "
                f"{self.elite_count} >= population_size {self.population_size}"
            )
        if not (np.isfinite(self.crossover_ratio) and self.crossover_ratio > 0):
            raise ValueError(
                f"crossover_ratio must be finite and > 0, got {self.crossover_ratio!r}"
            )
        if not (np.isfinite(self.function_tolerance) and self.function_tolerance >= 0):
            raise ValueError(
                f"function_tolerance must be finite and >= 0, got {self.function_tolerance!r}"
            )
        if self.initial_spread is not None and not (
            np.isfinite(self.initial_spread) and self.initial_spread > 0
        ):
            raise ValueError(
                f"initial_spread must be None or finite and > 0, got {self.initial_spread!r}"
            )
        if self.stall_test not in STALL_TESTS:
            raise ValueError(f"stall_test must be one of {STALL_TESTS}, got {self.stall_test!r}")

    @classmethod
    def paper(cls) -> GASettings:
        """Table 1: 500 individuals, at most 150 generations, elite 0.05, crossover 0.65
        (mutation the remaining 0.30), ratio 1.4; MATLAB's defaults elsewhere (stall window 50,
        tolerance 1e-6, uniform creation beside the initial chromosome)."""
        return cls(
            population_size=500,
            elite_fraction=0.05,
            crossover_fraction=0.65,
            crossover_ratio=1.4,
            max_generations=150,
            max_stall_generations=50,
            function_tolerance=1e-6,
            initial_spread=None,
            stall_test="average_change",
        )

    @classmethod
    def default(cls) -> GASettings:
        """Engineering default, not from the paper: 60 individuals, at most 100 generations,
        stall window 30, initial population spread around the initial chromosome; about 1/80
        of the paper's cost per run."""
        return cls(population_size=60, max_generations=100, max_stall_generations=30)

    @property
    def elite_count(self) -> int:
        """``ceil(elite_fraction * N)``, rounded first so that 0.05 * 500 gives 25, not 26."""
        return math.ceil(round(self.elite_fraction * self.population_size, 9))

    @property
    def crossover_count(self) -> int:
        """Crossover children: ``round(crossover_fraction * (N - EliteCount))``."""
        return _round_half_up(self.crossover_fraction * (self.population_size - self.elite_count))

    @property
    def mutation_count(self) -> int:
        """Mutation children: the remaining ``N - EliteCount - crossover_count``."""
        return self.population_size - self.elite_count - self.crossover_count

    @property
    def parent_count(self) -> int:
        """Parents selected per generation: two per crossover child, one per mutation child."""
        return 2 * self.crossover_count + self.mutation_count


def _check_fraction(name: str, value) -> None:
    real = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not (real and 0 <= value <= 1):
        raise ValueError(f"{name} must be in [0, 1], got {value!r}")


# --- input validation shared with the CMA-ES wrapper -------------------------------------


# --- operators ----------------------------------------------------------------------------


class GeneticAlgorithm(AskTellOptimiser):
    """MATLAB-style GA as an ask/tell state machine over whole generations.

    ``lower``, ``upper``: finite gene bounds; ``settings``: :class:`GASettings`; ``seed``:
    non-negative integer for the optimiser's own ``numpy.random.default_rng``; ``initial``:
    one chromosome ``(d,)`` or several ``(m, d)`` placed first in generation 0, or None.
    """

    def __init__(self, lower, upper, settings: GASettings, seed: int, initial=None):
        if not isinstance(settings, GASettings):
            raise ValueError(f"settings must be a GASettings, got {type(settings).__name__}")
        self.lower, self.upper = validate_bounds(lower, upper)
        self.settings = settings
        self.seed = validate_seed(seed)
        start = validate_initial(initial, self.lower, self.upper)
        if start is not None and start.shape[0] > settings.population_size:
            raise ValueError(
                f"{start.shape[0]} initial chromosomes exceed population_size "
                f"{settings.population_size}"
            )
        self._rng = np.random.default_rng(self.seed)
        self._population = self._initial_population(start)
        self._generation = -1
        self._best_history: list[float] = []
        self._best_x: np.ndarray | None = None
        self._best_f = np.inf
        self._step = MAX_STEP
        self._stop_reason: str | None = None

    # public protocol

    @property
    def evaluations(self) -> int:
        """Fitness values told so far: ``N (generation + 1)``."""
        return self.settings.population_size * (self._generation + 1)

    @property
    def best_x(self) -> np.ndarray | None:
        return None if self._best_x is None else self._best_x.copy()

    @property
    def best_f(self) -> float:
        return self._best_f

    @property
    def best_history(self) -> np.ndarray:
        """Best score of each scored generation, index = generation."""
        return np.array(self._best_history)

    @property
    def mutation_step(self) -> float:
        """Adaptive-feasible-mutation step size (scaled genes) used for the pending population."""
        return self._step

    def ask(self) -> np.ndarray:
        """The population to score next, ``(N, d)``; elites are its first rows."""
        self._require_running()
        return self._population.copy()

    def tell(self, scores) -> None:
        """Record the scores of the asked population, test stopping, breed the next one."""
        self._require_running()
        f = validate_scores(scores, self.settings.population_size)
        self._record(self._population, f)
        self._stop_reason = self._check_stop()
        if not self.stopped:
            self._population = self._breed(self._population, f)
        logger.debug(
            "GA generation %d: best %.5g, next mutation step %.3g (scaled genes)",
            self._generation,
            self._best_f,
            self._step,
        )

    # persistence

    def get_state(self) -> dict:
        """Picklable snapshot; :meth:`from_state` continues with bit-identical generations."""
        return {
            "optimizer": type(self).__name__,
            "lower": self.lower.copy(),
            "upper": self.upper.copy(),
            "settings": asdict(self.settings),
            "seed": self.seed,
            "rng_state": self._rng.bit_generator.state,
            "population": self._population.copy(),
            "generation": self._generation,
            "best_history": self.best_history,
            "best_x": self.best_x,
            "best_f": self._best_f,
            "step": self._step,
            "stop_reason": self._stop_reason,
        }

    @classmethod
    def from_state(cls, state: dict) -> GeneticAlgorithm:
        """Rebuild an optimiser from :meth:`get_state`."""
        opt = cls._restored(state, GASettings)
        opt._rng = restore_generator(state["rng_state"])
        opt._population = np.array(state["population"], dtype=float)
        opt._generation = int(state["generation"])
        opt._best_history = [float(v) for v in state["best_history"]]
        opt._best_x = None if state["best_x"] is None else np.array(state["best_x"], dtype=float)
        opt._best_f = float(state["best_f"])
        opt._step = float(state["step"])
        opt._stop_reason = state["stop_reason"]
        return opt

    # internals

    def _initial_population(self, start: np.ndarray | None) -> np.ndarray:
        n, d = self.settings.population_size, self.lower.size
        span = self.upper - self.lower
        count = n if start is None else n - start.shape[0]
        if start is None or self.settings.initial_spread is None:
            others = self.lower + self._rng.random((count, d)) * span
        else:
            centres = start[np.arange(count) % start.shape[0]]
            noise = self._rng.normal(size=(count, d)) * (self.settings.initial_spread * span)
            others = np.clip(centres + noise, self.lower, self.upper)
        return others if start is None else np.vstack([start, others])

    def _record(self, population: np.ndarray, f: np.ndarray) -> None:
        self._generation += 1
        i = int(np.argmin(f))
        self._best_history.append(float(f[i]))
        if self._best_x is None or f[i] < self._best_f:
            self._best_x, self._best_f = population[i].copy(), float(f[i])

    def _check_stop(self) -> str | None:
        s = self.settings
        if self._generation >= s.max_generations:
            return f"max_generations: reached {self._generation} generations"
        change = stall_change(
            np.array(self._best_history[1:]), s.max_stall_generations, s.stall_test
        )
        if change <= s.function_tolerance:
            kind = "average" if s.stall_test == "average_change" else "weighted average"
            return (
                f"stall: {kind} relative change of best <= {s.function_tolerance:g} "
                f"over {s.max_stall_generations} generations"
            )
        return None

    def _breed(self, population: np.ndarray, f: np.ndarray) -> np.ndarray:
        s = self.settings
        self._step = next_step_size(self._step, self._generation + 1, self._best_history)
        elites = population[np.argsort(f, kind="stable")[: s.elite_count]]
        expectation = rank_expectation(f, s.parent_count)
        parents = self._rng.permutation(stochastic_uniform(expectation, s.parent_count, self._rng))
        a, b = parents[0 : 2 * s.crossover_count : 2], parents[1 : 2 * s.crossover_count : 2]
        crossed = heuristic_crossover(
            population[a],
            population[b],
            f[a],
            f[b],
            s.crossover_ratio,
            self.lower,
            self.upper,
            self._rng,
        )
        mutated = adaptive_feasible_mutation(
            population[parents[2 * s.crossover_count :]],
            self._step,
            self.lower,
            self.upper,
            self._rng,
        )
        children = np.clip(np.vstack([crossed, mutated]), self.lower, self.upper)
        return np.vstack([elites, children])

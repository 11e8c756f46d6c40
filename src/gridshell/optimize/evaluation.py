"""The fitness of a chromosome as in the paper's Fig. 8, cached and evaluated in parallel.

Checks, in order; the first one that fails gives ``+inf`` and its reason:

1. the genes build a design (``ValueError`` from decoding or layout -> reason
   ``"invalid design: ..."``);
2. GC1-GC6 (:meth:`gridshell.design.design.Design.constraints`), no simulation (the reason names the
   first violation and how many more there are);
3. reachability of the final rod ends without stretching, no simulation;
4. the forward simulation (:func:`gridshell.simulation.simulate.simulate`) ran (a ``ValueError`` or
   ``ArithmeticError`` from building the rod network or solving -> ``"simulation failed:
   ..."``) and converged;
5. its equilibrium is stable (when ``require_stable``);
6. GC7, no node below the ground, the largest axial strain at most ``strain_limit``, no rod
   loop (no station farther than ``LOOP_DISTANCE_REL`` R_eq from the target,
   :attr:`gridshell.simulation.shape_fit.ShapeFit.loop`; unless ``reject_loops`` is False) and,
   when ``utilisation_limit`` is
   set, the largest utilisation of the rods (:mod:`gridshell.mechanics.stresses`) at most that
   limit (all are checked; the reason names each one violated).

A design passing all of them scores eq. (22) (R_eq text reading) and the reason ``"ok"``:
by default the paper's node mean (``SimulationResult.fit.fitness``), with
``FitnessSettings.measure = "station"`` the mean over stations fixed in rest arc length
(``SimulationResult.fit.station_fitness``, :mod:`gridshell.simulation.shape_fit`), which does
not move with the nodes per cell.

**Graded values.** Optimisers that must rank infeasible designs (CMA-ES, methods that need
finite values) can use :meth:`FitnessEvaluator.graded_fitness`: feasible designs keep eq. (22);
an infeasible one is graded by the check that failed (its stage) and a measure ``m >= 0`` of how
badly: the summed GC1-GC6 violation amounts
(:attr:`gridshell.design.constraints.ConstraintReport.total_amount`, m and rad), the
reachability excess ``worst_ratio - 1``, or, for a simulated shape that breaks GC7 or the strain
limit (one stage, ``"shape"``), the strain excess ``max_strain / strain_limit - 1`` plus the
ground depth in units of ``strain_limit * R_eq`` (``-z_min / (strain_limit R_eq)``: with the
1 % limit a node 1 % of R_eq below the ground weighs as much as a strain at twice the limit)
plus the rod-loop excess ``max station distance / (LOOP_DISTANCE_REL R_eq) - 1`` plus the
utilisation excess ``max_utilisation / utilisation_limit - 1``; 0 for the other
stages. GC7 and strain share a stage because neither is nearer to a valid design than the
other: with many rods the search crosses both (near the 26-rod Gaussian's initial chromosome,
which strains beyond the limit, most samples also sink below the ground).

- Checks before or without a shape (constraints, reachability, convergence, stability,
  invalid genes) score ``STAGE_PENALTY[stage] + m / (1 + m)``: each stage occupies its own
  band ``[base, base + 1)``, designs further from a simulation rank lower, and all rank behind
  every feasible design as long as eq. (22) stays below 10 (it is below 1 for the paper's
  targets).
- A simulated shape that breaks GC7 or the strain limit has its own eq. (22) value, so it is
  scored as a penalty on it, ``min(eq22 + w m, STAGE_PENALTY["shape"] + m / (1 + m))`` with
  ``w = FitnessSettings.shape_penalty_weight``: a design just over the limit ranks among the
  feasible designs next to it instead of behind all of them. Good designs often sit on the
  strain limit (the semi-ellipsoid's best designs do), and a band behind every feasible design
  works like a death penalty there: half of CMA-ES's samples near the optimum look infinitely
  bad. The weight trades that against time spent outside the limit: a design whose eq. (22)
  gains more than ``w`` per unit of excess ranks ahead of feasible ones. The default 0.1 keeps
  eq. (22) in charge of the shape: a rod loop 1 % of R_eq beyond its bound (``m = 0.2``) costs
  0.02, a few times eq. (22) of a good design (0.004-0.01 on the paper's targets). With a
  weight of 1 the excess outweighs eq. (22) a hundredfold, the graded value of a looping shape
  is in effect its largest station distance, and the local minima of that min-max held whole
  searches outside the feasible region (the 22-rod Gaussian at 13-23 % of R_eq, seeds 0, 1
  and 3; the 10-rod hemisphere, seed 3, at 6.2 %). The cap keeps badly failed shapes ahead of
  simulation failures.

The history always stores ``+inf`` for infeasible designs, and the best design of a run is the
best feasible one, whatever the optimiser was told.

**Cache.** Results are kept by the exact bytes of the float64 gene vector, so identical genes
(elites, duplicate children, repeated rows of one batch) are never simulated twice.

**Parallelism.** With ``workers > 1`` the designs still to simulate run on a
``ProcessPoolExecutor`` ("spawn" start method, so no state is inherited from the caller) and
come back in input order; each evaluation depends on its genes only, so fitness values are
identical for any worker count.
"""

from __future__ import annotations

import logging
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from typing import NamedTuple

import numpy as np

from gridshell.design.constraints import ConstraintSettings
from gridshell.design.design import Design
from gridshell.design.genes import check_rods_per_direction, gene_count
from gridshell.design.layout import FinalAngleReading, check_final_angle_reading
from gridshell.simulation import (
    LOOP_DISTANCE_REL,
    FitnessMeasure,
    SimulationResult,
    SimulationSettings,
    check_fitness_measure,
    simulate,
)

logger = logging.getLogger(__name__)

OK = "ok"

#: Base of the graded penalty of each failed check (see the module docstring).
STAGE_PENALTY = {
    "shape": 10.0,
    "stability": 12.0,
    "convergence": 13.0,
    "reachability": 20.0,
    "constraints": 30.0,
    "invalid": 40.0,
}


@dataclass(frozen=True)
class FitnessSettings:
    """What makes a design valid and how it is simulated.

    ``strain_limit``: largest admissible absolute axial strain (dimensionless, 0.01 = 1 %, the
    material limit); ``require_stable``: reject unstable equilibria; ``constraints``: GC3/GC5
    bounds and thresholds; ``simulation``: forward-simulation settings;
    ``final_angle_reading``: how final angles map to boundary points
    (:mod:`gridshell.design.layout`); ``graded``: tell the optimiser the finite graded values
    instead of ``+inf`` for infeasible designs (histories always store ``+inf``); None chooses per
    optimiser (:func:`gridshell.optimize.run.run_design`: graded for CMA-ES, +inf for the GA as
    in the paper); ``shape_penalty_weight``: weight ``w > 0`` of the excess in the graded value
    of a shape over the strain limit or below the ground, ``eq22 + w m`` (module docstring);
    ``measure``: the eq. (22) mean that scores a design, ``"node"`` (the paper's) or
    ``"station"`` (stations fixed in rest arc length, the same at every resolution);
    ``utilisation_limit``: largest admissible utilisation of the rods (1: the design strength;
    None: not checked, the default), needs a section with design strengths;
    ``reject_loops``: whether a rod loop fails the checks; None (the default) rejects them
    everywhere except in the GA's search (:func:`gridshell.optimize.run.run_design`): the
    area-based initial chromosome fits too loosely to pass (stations 17-97 % of R_eq from the
    target), and the GA's death penalty needs a feasible one. The certification and the
    reference checks always reject them.
    """

    strain_limit: float = 0.01
    require_stable: bool = True
    constraints: ConstraintSettings = field(default_factory=ConstraintSettings)
    simulation: SimulationSettings = field(default_factory=SimulationSettings)
    final_angle_reading: FinalAngleReading = "polar"
    graded: bool | None = None
    shape_penalty_weight: float = 0.1
    measure: FitnessMeasure = "node"
    utilisation_limit: float | None = None
    reject_loops: bool | None = None

    def __post_init__(self):
        for name in ("strain_limit", "shape_penalty_weight"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be finite and > 0, got {value!r}")
        check_final_angle_reading(self.final_angle_reading)
        check_fitness_measure(self.measure)
        limit = self.utilisation_limit
        if limit is not None:
            if isinstance(limit, bool) or not (np.isfinite(limit) and limit > 0):
                raise ValueError(f"utilisation_limit must be finite and > 0, got {limit!r}")
            if not self.simulation.section.has_strength:
                raise ValueError(
                    "utilisation_limit needs a rod with design strengths (bending_strength); "
                    f"the rod is a {self.simulation.section.describe()}"
                )

    def as_dict(self) -> dict:
        return asdict(self)


class Evaluation(NamedTuple):
    """Outcome of one chromosome: eq. (22) or +inf, the reason, the graded value, and
    whether a forward simulation was run for it."""

    fitness: float
    reason: str
    graded: float
    simulated: bool


def _reject(stage: str, reason: str, measure: float = 0.0, simulated: bool = False) -> Evaluation:
    m = max(float(measure), 0.0)  # m / (1 + m) written so that m = inf gives 1, not nan
    return Evaluation(np.inf, reason, STAGE_PENALTY[stage] + 1.0 - 1.0 / (1.0 + m), simulated)


def check_design(design: Design, settings: FitnessSettings) -> Evaluation | None:
    """GC1-GC6 and reachability (no simulation); None when the design passes."""
    report = design.constraints(settings.constraints)
    if not report.ok:
        first, more = report.violations[0], len(report.violations) - 1
        reason = f"{first.constraint}: {first.detail}" + (f" (+{more} more)" if more else "")
        return _reject("constraints", reason, report.total_amount)
    reach = design.reachability()
    if not reach.ok:
        return _reject("reachability", f"reachability: {reach.summary()}", reach.worst_ratio - 1)
    return None


def check_result(result: SimulationResult, settings: FitnessSettings) -> Evaluation:
    """Checks 4-7 on a simulated design, then its eq. (22) fitness."""
    if not result.converged:
        return _reject("convergence", f"not converged: {result.reason}", simulated=True)
    if settings.require_stable and not result.stability.stable:
        return _reject(
            "stability", f"unstable equilibrium: {result.stability.method}", simulated=True
        )
    reasons, measure = [], 0.0
    if not result.gc7_ok:
        reasons.append(f"GC7: node below the ground, z_min = {result.z_min:.4g} m")
        measure += -result.z_min / (settings.strain_limit * result.fit.equivalent_radius)
    if result.max_strain > settings.strain_limit:
        reasons.append(f"strain {result.max_strain:.4g} above the limit {settings.strain_limit:g}")
        measure += result.max_strain / settings.strain_limit - 1.0
    fit = result.fit
    if fit.loop and settings.reject_loops is not False:
        reasons.append(
            f"rod loop: a station {100 * fit.station_max_distance_rel:.3g} % of R_eq from the "
            f"target (bound {100 * LOOP_DISTANCE_REL:g} %)"
        )
        measure += fit.station_max_distance_rel / LOOP_DISTANCE_REL - 1.0
    limit = settings.utilisation_limit
    if limit is not None and result.stresses.max_utilisation > limit:
        reasons.append(
            f"utilisation {result.stresses.max_utilisation:.4g} above the limit {limit:g} "
            f"({result.stresses.worst()})"
        )
        measure += result.stresses.max_utilisation / limit - 1.0
    fitness = float(fit.fitness if settings.measure == "node" else fit.station_fitness)
    if not np.isfinite(fitness):
        reasons.append(f"eq. (22) is {fitness}: the target's residual has no value at some node")
    if reasons:
        rejected = _reject("shape", "; ".join(reasons), measure, simulated=True)
        if not np.isfinite(fitness):
            return rejected
        exact = fitness + settings.shape_penalty_weight * max(measure, 0.0)
        return rejected._replace(graded=min(exact, rejected.graded))
    return Evaluation(fitness, OK, fitness, True)


def evaluate_genes(target, n: int, genes: np.ndarray, settings: FitnessSettings) -> Evaluation:
    """Fig. 8 for one chromosome (see the module docstring); never raises for bad genes."""
    try:
        design = Design(target, n, genes, settings.final_angle_reading)
        rejected = check_design(design, settings)
    except ValueError as exc:
        return _reject("invalid", f"invalid design: {exc}")
    if rejected is not None:
        return rejected
    try:
        result = simulate(design, settings.simulation)
    except (ValueError, ArithmeticError) as exc:
        return _reject(
            "convergence", f"simulation failed: {type(exc).__name__}: {exc}", simulated=True
        )
    return check_result(result, settings)


_WORKER_CONTEXT: tuple | None = None


def _init_worker(target, n: int, settings: FitnessSettings) -> None:
    global _WORKER_CONTEXT
    _WORKER_CONTEXT = (target, n, settings)


def _evaluate_in_worker(genes: np.ndarray) -> Evaluation:
    target, n, settings = _WORKER_CONTEXT
    return evaluate_genes(target, n, genes, settings)


def _as_matrix(genes_matrix, d: int) -> np.ndarray:
    x = np.ascontiguousarray(np.atleast_2d(np.asarray(genes_matrix, dtype=np.float64)))
    if x.ndim != 2 or x.shape[1] != d:
        raise ValueError(f"genes must have shape (k, {d}), got {np.shape(genes_matrix)}")
    return x


class FitnessEvaluator:
    """Fitness of batches of chromosomes for ``target`` with ``n`` rods per direction.

    ``workers``: processes for the simulations (1: in this process). Use as a context manager
    (or call :meth:`close`) to shut the worker pool down. ``n_simulations`` counts the forward
    simulations run so far; ``cache`` maps gene bytes to :class:`Evaluation`.
    """

    def __init__(self, target, n: int, settings: FitnessSettings | None = None, workers: int = 1):
        if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
            raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
        self.target = target
        self.n = check_rods_per_direction(n)
        self.settings = settings or FitnessSettings()
        self.workers = int(workers)
        self.gene_count = gene_count(self.n, bool(target.symmetric))
        self.cache: dict[bytes, Evaluation] = {}
        self.n_simulations = 0
        self._pool: ProcessPoolExecutor | None = None

    def __enter__(self) -> FitnessEvaluator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Shut the worker pool down (it is started again when needed)."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    def evaluate(self, genes_matrix) -> tuple[np.ndarray, list[str], int]:
        """Fitness ``(k,)`` (+inf when infeasible), reasons and simulations run for the rows."""
        evaluations, ran = self._evaluations(genes_matrix)
        fitness = np.array([e.fitness for e in evaluations])
        return fitness, [e.reason for e in evaluations], ran

    def graded_fitness(self, genes_matrix) -> np.ndarray:
        """Finite values ``(k,)``: eq. (22) or the graded penalty (module docstring)."""
        evaluations, _ = self._evaluations(genes_matrix)
        return np.array([e.graded for e in evaluations])

    def export_cache(self) -> dict[bytes, tuple]:
        """The cache as plain tuples (picklable without this module)."""
        return {key: tuple(value) for key, value in self.cache.items()}

    def load_cache(self, cache: dict[bytes, tuple]) -> None:
        """Add entries saved by :meth:`export_cache`."""
        self.cache.update({key: Evaluation(*value) for key, value in cache.items()})

    def _evaluations(self, genes_matrix) -> tuple[list[Evaluation], int]:
        x = _as_matrix(genes_matrix, self.gene_count)
        keys = [row.tobytes() for row in x]
        missing = list(dict.fromkeys(k for k in keys if k not in self.cache))
        rows = [np.frombuffer(k, dtype=np.float64).copy() for k in missing]
        new = self._run(rows)
        self.cache.update(zip(missing, new, strict=True))
        ran = sum(e.simulated for e in new)
        self.n_simulations += ran
        return [self.cache[k] for k in keys], ran

    def _run(self, rows: list[np.ndarray]) -> list[Evaluation]:
        if self.workers == 1 or len(rows) <= 1:
            return [evaluate_genes(self.target, self.n, g, self.settings) for g in rows]
        return list(self._executor().map(_evaluate_in_worker, rows))

    def _executor(self) -> ProcessPoolExecutor:
        if self._pool is None:
            logger.info(
                "starting %d simulation worker processes (spawn) for %s, %d rods",
                self.workers,
                self.target.name,
                2 * self.n,
            )
            self._pool = ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=multiprocessing.get_context("spawn"),
                initializer=_init_worker,
                initargs=(self.target, self.n, self.settings),
            )
        return self._pool

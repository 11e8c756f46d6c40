"""A complete inverse-design run: optimiser + Fig. 8 fitness + history, resumable, then refinement.

:func:`run_design` seeds the optimiser (GA or CMA-ES) with the area-based initial chromosome
(clipped to the gene bounds), evaluates generation after generation with a
:class:`~gridshell.optimize.evaluation.FitnessEvaluator`, and rewrites the history file
(:mod:`gridshell.optimize.history`) after each one. The best design is then optionally refined
(:mod:`gridshell.optimize.refine`), re-simulated, and its simulation dataset written beside
the history (:func:`~gridshell.optimize.history.best_path`).

**Resume.** When ``out`` already holds a history of the same configuration (target, rods,
optimiser and its settings, seed, fitness settings), the run continues after its last complete
generation: the optimiser is rebuilt from its saved state and the evaluator's cache is restored,
so no design is simulated again and the result equals that of an uninterrupted run. A history
of another configuration is refused, naming the differences, unless ``overwrite=True``. The
worker count and the refinement are not part of the configuration.

Progress reports and the outcome are in :mod:`gridshell.optimize.outcome`.
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Callable
from dataclasses import asdict, replace
from pathlib import Path
from typing import Literal

import numpy as np

from gridshell.design.constraints import ConstraintSettings
from gridshell.design.design import Design
from gridshell.design.genes import check_rods_per_direction, gene_names, half_count
from gridshell.design.initial_guess import initial_genes
from gridshell.io import simulation_dataset, to_json, write_dataset
from gridshell.optimize.cmaes import CMAES, CMAESSettings
from gridshell.optimize.evaluation import FitnessEvaluator, FitnessSettings
from gridshell.optimize.ga import GASettings, GeneticAlgorithm
from gridshell.optimize.history import (
    GenerationRecord,
    History,
    best_path,
    final_variables,
    pack_state,
    read_history,
    unpack_state,
)
from gridshell.optimize.outcome import DesignOutcome, GenerationReport, progress_line
from gridshell.optimize.protocol import AskTellOptimiser
from gridshell.optimize.refine import RefineOutcome, RefineSettings
from gridshell.optimize.refine import refine as refine_design
from gridshell.simulation import simulate

logger = logging.getLogger(__name__)

#: Optimisers a design run can use: "ga" the paper's genetic algorithm, "cmaes" CMA-ES.
OptimizerName = Literal["ga", "cmaes"]
OPTIMIZERS: dict[OptimizerName, type[AskTellOptimiser]] = {"ga": GeneticAlgorithm, "cmaes": CMAES}


def gene_bounds(names, constraints: ConstraintSettings) -> tuple[np.ndarray, np.ndarray]:
    """Box bounds per gene: ``radius_bounds`` (m) for ``R_*``, ``angle_bounds`` (rad) for
    ``theta_*``."""
    pairs = [
        constraints.radius_bounds if name.startswith("R_") else constraints.angle_bounds
        for name in names
    ]
    return np.array([p[0] for p in pairs], dtype=float), np.array(
        [p[1] for p in pairs], dtype=float
    )


def run_config(
    target, n: int, optimizer: OptimizerName, seed: int, settings, fitness: FitnessSettings
) -> dict:
    """Everything that determines the search, as compared on resume."""
    return {
        "target": {
            "name": target.name,
            "kind": target.kind,
            "params": target.params,
            "formula": target.formula,
            "a": target.a,
            "b": target.b,
        },
        "rods": 2 * n,
        "optimizer": optimizer,
        "seed": seed,
        "optimizer_settings": asdict(settings),
        "fitness": fitness.as_dict(),
    }


def config_differences(stored: str, current: str) -> list[str]:
    """Dotted keys whose values differ between two configuration JSON texts."""

    def flat(value, prefix=""):
        if isinstance(value, dict):
            return {
                k: v
                for key, item in value.items()
                for k, v in flat(item, f"{prefix}{key}.").items()
            }
        return {prefix.rstrip("."): value}

    a, b = flat(json.loads(stored)), flat(json.loads(current))
    return [
        f"{key}: stored {a.get(key, '(absent)')!r}, now {b.get(key, '(absent)')!r}"
        for key in sorted(set(a) | set(b))
        if a.get(key) != b.get(key)
    ]


#: CMA-ES step for gridshell genes with 10 rods, in scaled units: the radius bounds are wide
#: (0.1-3 m) next to the radii that matter (0.4-0.8 m), so the generic 0.25 throws most samples
#: out of GC3-GC6. Measured on the hemisphere (10 rods, 300 evaluations, seed 0): best fitness
#: 0.042 with 0.25, 0.017 with 0.08.
DESIGN_SIGMA0 = 0.08


def rod_scaled_sigma0(sigma0: float, n: int) -> float:
    """CMA-ES step for ``n`` rods per direction from the step ``sigma0`` meant for 10 rods.

    The rods of a quarter split the right angle into ``h - 1`` gaps (``h = (n + 1) / 2``); a
    step that is a fair fraction of a gap with 10 rods (``h - 1 = 2``) reorders the rods (GC5,
    GC6) or pushes the outer ones off the footprint (GC4) in almost every sample with 26 rods, so
    the step shrinks with the gap: ``sigma0 * 2 / (h - 1)``. Measured on the Gaussian (seed 0,
    2 edges per cell): with 0.08, no feasible sample in 300 evaluations for 26 rods; with the
    scaled steps, feasible designs within 250 evaluations for 18 and 26 rods.
    """
    return float(sigma0) * 2.0 / (half_count(n) - 1)


def default_settings(optimizer: OptimizerName) -> GASettings | CMAESSettings:
    """Settings of a design run given none: :meth:`GASettings.default` for the GA, and for
    CMA-ES :class:`CMAESSettings` with ``sigma0 = DESIGN_SIGMA0`` (the step for 10 rods, scaled
    to the rod count by the run)."""
    if optimizer not in OPTIMIZERS:
        raise ValueError(f"unknown optimizer {optimizer!r} (valid: {', '.join(OPTIMIZERS)})")
    return GASettings.default() if optimizer == "ga" else CMAESSettings(sigma0=DESIGN_SIGMA0)


def _optimizer_settings(optimizer: OptimizerName, n: int, ga_settings, cmaes_settings):
    """The optimiser's settings; the CMA-ES step scaled to the rod count
    (:func:`rod_scaled_sigma0`), so that the run records the step it used."""
    defaults = default_settings(optimizer)
    if optimizer == "ga":
        return ga_settings or defaults
    settings = cmaes_settings or defaults
    return replace(settings, sigma0=rod_scaled_sigma0(settings.sigma0, n))


def _budget(settings: GASettings | CMAESSettings) -> str:
    """The search budget of ``settings`` in words (for the log)."""
    if isinstance(settings, GASettings):
        return f"at most {settings.max_generations} generations of {settings.population_size}"
    return f"{settings.max_evaluations} evaluations, {settings.restarts} restarts"


def _resume(out, overwrite: bool, config: str) -> tuple[list[GenerationRecord], bytes | None]:
    """Records and state of an existing history of this configuration (none for a fresh run)."""
    if out is None or overwrite or not Path(out).exists():
        if out is not None:
            if Path(out).exists():
                logger.info("replacing the history %s (overwrite)", out)
            best_path(out).unlink(missing_ok=True)
        return [], None
    try:
        stored, records, state = read_history(out)
    except (OSError, ValueError) as exc:
        raise ValueError(
            f"{out} exists and is not a readable design history ({exc}); "
            "pass overwrite=True (--overwrite) to replace it"
        ) from None
    diffs = config_differences(stored, config)
    if diffs:
        raise ValueError(
            f"{out} holds a run with other settings ({'; '.join(diffs)}); pass "
            "overwrite=True (--overwrite) to start afresh"
        )
    return records, state


class _Session:
    """One session of a run: the optimiser, the evaluator, the history and the clocks."""

    def __init__(
        self, opt, evaluator: FitnessEvaluator, history: History, out, progress, graded: bool
    ):
        self.opt, self.evaluator, self.history = opt, evaluator, history
        self.out, self.progress, self.graded = out, progress, graded
        last = history.records[-1] if history.records else None
        self.sims_before = last.n_simulations if last else 0
        self.time_before = last.wall_time if last else 0.0
        self.started = time.perf_counter()

    @property
    def n_simulations(self) -> int:
        return self.sims_before + self.evaluator.n_simulations

    @property
    def elapsed(self) -> float:
        return self.time_before + time.perf_counter() - self.started

    def state(self) -> bytes:
        return pack_state(self.opt.get_state(), self.evaluator.export_cache())

    def generation(self) -> None:
        """Ask, evaluate, tell, record and write one generation, then report it."""
        x = self.opt.ask()
        fitness, reasons, _ = self.evaluator.evaluate(x)
        self.opt.tell(self.evaluator.graded_fitness(x) if self.graded else fitness)
        self.history.append(
            GenerationRecord(x.copy(), fitness, tuple(reasons), self.n_simulations, self.elapsed)
        )
        if self.out is not None:
            self.history.write(self.out, self.state())
        best, _ = self.history.best()
        report = GenerationReport(
            self.history.generations - 1,
            len(fitness),
            int(np.isfinite(fitness).sum()),
            best,
            self.n_simulations,
            self.elapsed,
        )
        logger.debug("%s", progress_line(report))
        if self.progress is not None:
            self.progress(report)


def _restore(optimizer: OptimizerName, state: bytes, evaluator: FitnessEvaluator):
    """The optimiser saved in ``state``; its fitness cache goes back into ``evaluator``."""
    opt_state, cache = unpack_state(state)
    evaluator.load_cache(cache)
    return OPTIMIZERS[optimizer].from_state(opt_state)


def _final_design(session: _Session, lower, upper, refine_settings: RefineSettings | None):
    """The best design, refined when ``refine_settings`` is given and the best is feasible:
    (genes, refinement or None)."""
    best_f, best_g = session.history.best()
    if refine_settings is None or not np.isfinite(best_f):
        return best_g, None
    outcome = refine_design(session.evaluator, best_g, lower, upper, refine_settings)
    return outcome.genes, outcome


def run_design(
    target,
    n: int,
    optimizer: OptimizerName = "ga",
    seed: int = 0,
    workers: int = 1,
    out: Path | str | None = None,
    refine: bool = False,
    ga_settings: GASettings | None = None,
    cmaes_settings: CMAESSettings | None = None,
    fitness_settings: FitnessSettings | None = None,
    progress: Callable[[GenerationReport], None] | None = None,
    overwrite: bool = False,
    refine_settings: RefineSettings | None = None,
) -> DesignOutcome:
    """Inverse design of ``target`` with ``n`` rods per direction (module docstring).

    ``optimizer``: ``"ga"`` (``ga_settings``, default :meth:`GASettings.default`) or
    ``"cmaes"`` (``cmaes_settings``); ``workers``: simulation processes; ``out``: history file
    (None: nothing written, no resume); ``refine``: least-squares refinement of the best design
    (``refine_settings``); ``progress``: called with a :class:`GenerationReport` after each
    generation is written (an exception raised there stops the run, which can be resumed).
    With ``fitness_settings.graded`` None, CMA-ES is told the graded values of infeasible
    designs (:mod:`gridshell.optimize.evaluation`) and the GA +inf, as in the paper.
    """
    n = check_rods_per_direction(n)
    settings = _optimizer_settings(optimizer, n, ga_settings, cmaes_settings)
    fitness_settings = fitness_settings or FitnessSettings()
    names = gene_names(n, target.symmetric)
    lower, upper = gene_bounds(names, fitness_settings.constraints)
    config = to_json(run_config(target, n, optimizer, seed, settings, fitness_settings))
    attrs = {
        "target_name": target.name,
        "target_kind": target.kind,
        "rods": np.int64(2 * n),
        "optimizer": optimizer,
        "seed": np.int64(seed),
    }
    logger.info(
        "design run: target %s, %d rods, optimizer %s, seed %d, budget %s, %d worker(s)%s",
        target.name,
        2 * n,
        optimizer,
        seed,
        _budget(settings),
        workers,
        f", history {out}" if out is not None else "",
    )
    records, state = _resume(out, overwrite, config)
    if records:
        logger.info(
            "resuming from %s after generation %d (%d generations read)",
            out,
            len(records) - 1,
            len(records),
        )
    with FitnessEvaluator(target, n, fitness_settings, workers) as evaluator:
        if state is None:
            start = np.clip(
                initial_genes(target, n, fitness_settings.final_angle_reading), lower, upper
            )
            opt = OPTIMIZERS[optimizer](lower, upper, settings, seed, start)
        else:
            opt = _restore(optimizer, state, evaluator)
        graded = (
            optimizer == "cmaes" if fitness_settings.graded is None else fitness_settings.graded
        )
        session = _Session(
            opt,
            evaluator,
            History(names, target.kind, config, attrs, records),
            out,
            progress,
            graded,
        )
        while not opt.stopped:
            session.generation()
        logger.info(
            "%s stopped after %d generations, best fitness %.5g: %s",
            optimizer,
            session.history.generations,
            session.history.best()[0],
            opt.stop_reason,
        )
        search_sims = session.n_simulations
        genes, refinement = _final_design(
            session, lower, upper, (refine_settings or RefineSettings()) if refine else None
        )
        fitness, reasons, _ = evaluator.evaluate(genes[None, :])  # cached: no simulation
    return _finish(
        session, genes, float(fitness[0]), reasons[0], refinement, search_sims, len(records)
    )


def _finish(
    session: _Session,
    genes,
    fitness: float,
    reason: str,
    refinement: RefineOutcome | None,
    search_sims: int,
    resumed: int,
) -> DesignOutcome:
    """Re-simulate the final design, write the final history and best dataset, summarise."""
    ev = session.evaluator
    design = Design(ev.target, ev.n, genes, ev.settings.final_angle_reading)
    result = simulate(design, ev.settings.simulation)
    total = search_sims + (refinement.n_simulations if refinement else 0) + 1
    best_f, best_g = session.history.best()
    out = session.out
    if out is not None:
        final = final_variables(
            session.history.gene_names,
            ev.target.kind,
            genes,
            fitness,
            reason,
            best_g,
            best_f,
            total,
            refinement,
        )
        session.history.write(out, session.state(), final)
        ds = simulation_dataset(result, design, ev.settings.simulation)
        ds.attrs |= {
            "design_history": Path(out).name,
            "final_reason": reason,
            "optimizer": session.history.attrs["optimizer"],
        }
        write_dataset(ds, best_path(out))
    return DesignOutcome(
        gene_names=list(session.history.gene_names),
        genes=np.array(genes),
        fitness=fitness,
        reason=reason,
        optimizer_genes=best_g,
        optimizer_fitness=best_f,
        stop_reason=str(session.opt.stop_reason),
        generations=session.history.generations,
        n_simulations=total,
        optimizer_simulations=search_sims,
        wall_time=session.elapsed,
        resumed_generations=resumed,
        refinement=refinement,
        history_path=Path(out) if out is not None else None,
        best_path=best_path(out) if out is not None else None,
    )

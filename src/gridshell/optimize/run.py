"""A complete inverse-design run: optimiser + Fig. 8 fitness + history, resumable, then refinement.

:func:`run_design` seeds the optimiser (GA or CMA-ES) with the area-based initial chromosome
or the paper's Table 2 design (``start``, :func:`~gridshell.optimize.run_settings.start_genes`;
clipped to the gene bounds) and optionally the local optimum SLSQP reaches from there
(:func:`~gridshell.optimize.local.local_start`), evaluates generation after generation with a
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

**Round-off.** BLAS runs on one thread throughout (as every simulation does), so a seed gives
the same run from the library, the CLI or the pipeline: SLSQP's local start and the
certification follow round-off, and multithreaded BLAS sums in another order. Progress reports
and the outcome are in :mod:`gridshell.optimize.outcome`.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from gridshell.design.design import Design
from gridshell.design.genes import check_rods_per_direction, gene_names
from gridshell.io import simulation_dataset, to_json, write_dataset
from gridshell.optimize.certify import CertifyOutcome, CertifySettings, certify
from gridshell.optimize.cmaes import CMAESSettings
from gridshell.optimize.evaluation import FitnessEvaluator, FitnessSettings
from gridshell.optimize.ga import GASettings
from gridshell.optimize.history import (
    GenerationRecord,
    History,
    best_path,
    final_variables,
    pack_state,
    unpack_state,
)
from gridshell.optimize.local import LocalStart, local_start
from gridshell.optimize.outcome import DesignOutcome, GenerationReport, progress_line
from gridshell.optimize.refine import RefineOutcome, RefineSettings
from gridshell.optimize.refine import refine as refine_design
from gridshell.optimize.run_settings import (
    OPTIMIZERS,
    OptimizerName,
    StartPoint,
    gene_bounds,
    optimizer_settings,
    resume_history,
    run_config,
    start_genes,
)
from gridshell.simulation import simulate
from gridshell.solvers.linalg import single_threaded_blas
from gridshell.surfaces import Target

logger = logging.getLogger(__name__)


def _budget(settings: GASettings | CMAESSettings) -> str:
    """The search budget of ``settings`` in words (for the log)."""
    if isinstance(settings, GASettings):
        return f"at most {settings.max_generations} generations of {settings.population_size}"
    return f"{settings.max_evaluations} evaluations, {settings.restarts} restarts"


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


def _certified(session: _Session, genes, lower, upper, settings: CertifySettings | None):
    """The certification of the search (its history and, first, ``genes``) at the reference
    resolution, or None when not asked for. A search without a feasible design offers its
    designs nearest to validity (lowest graded values): one failing on a small rod loop or
    strain excess can be valid at the reference, or be made so by the SLSQP phase."""
    if settings is None:
        return None
    records = session.history.records
    evaluated = np.concatenate([genes[None, :], *(r.genes for r in records)])
    ev = session.evaluator
    if np.isfinite(session.history.best()[0]):
        fitness, _, _ = ev.evaluate(genes[None, :])  # cached: no simulation
        values = np.concatenate([fitness, *(r.fitness for r in records)])
    else:
        values = ev.graded_fitness(evaluated)  # cached: no simulation
    return certify(ev.target, ev.n, evaluated, values, ev.settings, lower, upper, settings)


@single_threaded_blas
def run_design(
    target: Target,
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
    certify: bool = False,
    certify_settings: CertifySettings | None = None,
    start: StartPoint | np.ndarray = "initial",
    local_start_iterations: int = 0,
) -> DesignOutcome:
    """Inverse design of ``target`` with ``n`` rods per direction (see the module docstring).

    Parameters
    ----------
    target : Target
        The surface to reach.
    n : int
        Rods per direction (odd, >= 3).
    optimizer : {"ga", "cmaes"}
        The paper's genetic algorithm (``ga_settings``, default :meth:`GASettings.default`) or
        CMA-ES (``cmaes_settings``).
    seed : int
        Seed of the optimiser; the same seed gives the same run, whatever ``workers``.
    workers : int
        Processes that run the forward simulations.
    out : path, optional
        History file, rewritten after each generation; a run with the same configuration
        resumes from it. None writes nothing and cannot resume.
    refine : bool
        Least-squares refinement of the best design (``refine_settings``).
    fitness_settings : FitnessSettings, optional
        Constraints, strain limit, search resolution. With ``graded`` None, CMA-ES is told the
        graded values of infeasible designs (:mod:`gridshell.optimize.evaluation`) and the GA
        +inf, as in the paper; with ``reject_loops`` None, the GA's search admits rod loops
        (its initial chromosome has them), CMA-ES's does not.
    progress : callable, optional
        Called with a :class:`GenerationReport` after each generation is written; an exception
        raised there stops the run, which can be resumed.
    overwrite : bool
        Replace a history of another configuration instead of refusing it.
    certify : bool
        Choose and polish the final design at the reference resolution
        (:mod:`gridshell.optimize.certify`, ``certify_settings``, default
        :class:`CertifySettings`); the outcome's fitness and verdict are then those at the
        reference, and the design's dataset is simulated there. Like the refinement, not part
        of the configuration a resumed run must match.
    start : {"initial", "paper"} or array
        Where the search starts: the area-based initial guess (eqs. 19-20), the paper's Table 2
        design (its four targets, 10 rods), or a chromosome, e.g. another rod's design. Part of
        the configuration a resumed run must match (when not "initial").
    local_start_iterations : int
        SLSQP iterations at the search resolution from ``start`` before the search
        (:func:`gridshell.optimize.local.local_start`; 0: none, the paper's method); the
        optimiser's first generation scores its best design beside ``start`` (CMA-ES still
        spreads from ``start``; half the GA's initial population spreads from each). Part of
        the configuration (when not 0).

    Returns
    -------
    DesignOutcome
        The final design (genes, eq. 22 fitness, verdict), the optimiser's best, the stop
        reason, simulation counts, wall time (s) and the paths written.
    """
    n = check_rods_per_direction(n)
    settings = optimizer_settings(optimizer, n, ga_settings, cmaes_settings)
    fitness_settings = fitness_settings or FitnessSettings()
    if fitness_settings.reject_loops is None:
        fitness_settings = replace(fitness_settings, reject_loops=optimizer != "ga")
    names = gene_names(n, target.symmetric)
    lower, upper = gene_bounds(names, fitness_settings.constraints)
    begin = start_genes(target, n, fitness_settings.final_angle_reading, start)
    config = run_config(target, n, optimizer, seed, settings, fitness_settings)
    begun = start if isinstance(start, str) else begin.tolist()
    config = config if begun == "initial" else config | {"start": begun}
    if local_start_iterations:
        config |= {"local_start_iterations": local_start_iterations}
    config = to_json(config)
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
    records, state = resume_history(out, overwrite, config)
    local = None
    if local_start_iterations:  # deterministic: repeated on resume, for its record
        iterations = local_start_iterations
        local = local_start(target, n, begin, fitness_settings, lower, upper, iterations)
        if not np.array_equal(local.genes, begin):
            begin = np.stack([begin, local.genes])  # both scored in the first generation
    if records:
        logger.info(
            "resuming from %s after generation %d (%d generations read)",
            out,
            len(records) - 1,
            len(records),
        )
    with FitnessEvaluator(target, n, fitness_settings, workers) as evaluator:
        if state is None:
            opt = OPTIMIZERS[optimizer](lower, upper, settings, seed, np.clip(begin, lower, upper))
        else:
            opt = _restore(optimizer, state, evaluator)
        graded = (
            optimizer == "cmaes" if fitness_settings.graded is None else fitness_settings.graded
        )
        history = History(names, target.kind, config, attrs, records)
        session = _Session(opt, evaluator, history, out, progress, graded)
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
        if certify:
            certify_settings = certify_settings or CertifySettings()
        certification = _certified(
            session, genes, lower, upper, certify_settings if certify else None
        )
    if certification is not None:
        c = certification
        genes, fitness, reasons = c.genes, [c.fitness], [c.reason]
    return _finish(
        session,
        genes,
        float(fitness[0]),
        reasons[0],
        refinement,
        search_sims,
        len(records),
        certification,
        certify_settings,
        local,
    )


def _finish(
    session: _Session,
    genes,
    fitness: float,
    reason: str,
    refinement: RefineOutcome | None,
    search_sims: int,
    resumed: int,
    certification: CertifyOutcome | None,
    certify_settings: CertifySettings | None,
    local: LocalStart | None,
) -> DesignOutcome:
    """Re-simulate the final design (at the reference resolution when certified), write the
    final history and best dataset, summarise (the local start's simulations and time
    included)."""
    ev = session.evaluator
    design = Design(ev.target, ev.n, genes, ev.settings.final_angle_reading)
    simulation = certify_settings.simulation if certification else ev.settings.simulation
    result = simulate(design, simulation)
    total = search_sims + (refinement.n_simulations if refinement else 0) + 1
    total += local.n_simulations if local else 0
    wall_time = session.elapsed + (local.simulation_time if local else 0.0)
    equivalent = None
    if certification is not None:
        total += certification.n_simulations
        per_reference = certification.simulation_time / max(certification.n_simulations, 1)
        search_time = wall_time - certification.simulation_time
        equivalent = search_time / per_reference + certification.n_simulations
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
            certification,
            local,
        )
        session.history.write(out, session.state(), final)
        ds = simulation_dataset(result, design, simulation)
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
        wall_time=wall_time,
        resumed_generations=resumed,
        refinement=refinement,
        history_path=Path(out) if out is not None else None,
        best_path=best_path(out) if out is not None else None,
        certification=certification,
        reference_equivalent=equivalent,
        local_start=local,
    )

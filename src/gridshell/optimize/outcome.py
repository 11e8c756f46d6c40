"""What a design run reports: progress after each generation and the final outcome, with their
one-line and multi-line text forms (printed by the CLI, logged by the pipeline)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gridshell.optimize.certify import CertifyOutcome
from gridshell.optimize.local import LocalStart
from gridshell.optimize.refine import RefineOutcome


@dataclass(frozen=True)
class GenerationReport:
    """Progress after one generation: its index and size, feasible designs in it, the best
    fitness so far, simulations and seconds since the start of the run."""

    generation: int
    population_size: int
    n_feasible: int
    best_fitness: float
    n_simulations: int
    elapsed: float


@dataclass(frozen=True)
class DesignOutcome:
    """Result of :func:`run_design`.

    ``genes``/``fitness``/``reason``: the final design (refined when the refinement was
    accepted; with certification, the certified design and its fitness and verdict at the
    reference resolution); ``optimizer_*``: the optimiser's best; ``n_simulations``: all
    forward simulations (local start, search, refinement, certification, final
    re-simulation),
    ``optimizer_simulations`` those of the search; ``reference_equivalent``: the simulation
    time of the whole run in simulations of the reference resolution (the certification's
    mean; None without certification);
    ``wall_time`` (s) over all sessions of the run; ``resumed_generations``: generations read
    from an existing history (0 for a fresh run); ``local_start``: the SLSQP start at the
    search resolution (None without one).
    """

    gene_names: list[str]
    genes: np.ndarray
    fitness: float
    reason: str
    optimizer_genes: np.ndarray
    optimizer_fitness: float
    stop_reason: str
    generations: int
    n_simulations: int
    optimizer_simulations: int
    wall_time: float
    resumed_generations: int
    refinement: RefineOutcome | None
    history_path: Path | None
    best_path: Path | None
    certification: CertifyOutcome | None = None
    reference_equivalent: float | None = None
    local_start: LocalStart | None = None

    @property
    def refined_fitness(self) -> float | None:
        """Eq. (22) of the refinement's proposal (None without refinement)."""
        return None if self.refinement is None else self.refinement.candidate_fitness


def progress_line(report: GenerationReport) -> str:
    """One line per generation: index, best fitness so far, simulations, elapsed time."""
    return (
        f"generation {report.generation:4d}  best fitness {report.best_fitness:10.5g}  "
        f"feasible {report.n_feasible:4d}/{report.population_size:<4d}  "
        f"simulations {report.n_simulations:6d}  elapsed {report.elapsed:8.1f} s"
    )


def design_summary(outcome: DesignOutcome) -> list[str]:
    """Final summary of a design run."""
    refined = outcome.refinement
    lines = [
        f"stopped: {outcome.stop_reason} after {outcome.generations} generations"
        + (f" ({outcome.resumed_generations} resumed)" if outcome.resumed_generations else ""),
        f"best fitness (eq. 22): {outcome.fitness:.5g} ({outcome.reason})",
        f"optimizer best: {outcome.optimizer_fitness:.5g}",
    ]
    local = outcome.local_start
    if local is not None:
        lines.insert(
            0,
            f"local start: {local.fitness:.5g} ({local.reason}), {local.n_simulations} simulations",
        )
    if refined is not None:
        verdict = "accepted" if refined.accepted else f"rejected ({refined.candidate_reason})"
        lines.append(
            f"refinement: {refined.candidate_fitness:.5g}, {verdict}, "
            f"{refined.n_simulations} simulations"
        )
    certified = outcome.certification
    if certified is not None:
        lines.append(
            f"certified at {certified.nodes_per_cell} edges per cell: "
            f"{certified.fitness:.5g} ({certified.reason}), {certified.n_simulations} "
            f"simulations; the run cost {outcome.reference_equivalent:.0f} reference simulations"
        )
    lines += [
        "genes: "
        + ", ".join(f"{k}={v:.6g}" for k, v in zip(outcome.gene_names, outcome.genes, strict=True)),
        f"simulations: {outcome.n_simulations} (search {outcome.optimizer_simulations}); "
        f"wall time {outcome.wall_time:.1f} s",
        f"wrote {outcome.history_path} and {outcome.best_path}",
    ]
    return lines

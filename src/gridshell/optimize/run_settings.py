"""What defines a design run: the optimisers and their default settings, the CMA-ES step for the
rod count, the genes' box bounds, the chromosome a search starts from, and the configuration a
history records (a resumed run must have the same)."""

from __future__ import annotations

import json
import logging
from dataclasses import asdict, replace
from pathlib import Path
from typing import Literal, get_args

import numpy as np

from gridshell.design.constraints import ConstraintSettings
from gridshell.design.design import paper_design
from gridshell.design.genes import gene_names, half_count
from gridshell.design.initial_guess import initial_genes
from gridshell.optimize.cmaes import CMAES, CMAESSettings
from gridshell.optimize.evaluation import FitnessSettings
from gridshell.optimize.ga import GASettings, GeneticAlgorithm
from gridshell.optimize.history import best_path, read_history
from gridshell.optimize.protocol import AskTellOptimiser
from gridshell.surfaces import PAPER_TARGETS, Target, paper_target

logger = logging.getLogger(__name__)

#: Optimisers a design run can use: "ga" the paper's genetic algorithm, "cmaes" CMA-ES.
OptimizerName = Literal["ga", "cmaes"]
OPTIMIZERS: dict[OptimizerName, type[AskTellOptimiser]] = {"ga": GeneticAlgorithm, "cmaes": CMAES}
#: Where a search starts: the area-based initial guess or the paper's Table 2 design.
StartPoint = Literal["initial", "paper"]
START_POINTS: tuple[str, ...] = get_args(StartPoint)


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
#: out of GC3-GC6; 0.15 keeps most samples feasible and still reaches the 10-rod Gaussian's
#: better basin, which 0.08 misses (docs/inverse-design.md).
DESIGN_SIGMA0 = 0.15


def rod_scaled_sigma0(sigma0: float, n: int) -> float:
    """CMA-ES step for ``n`` rods per direction from the step ``sigma0`` meant for 10 rods.

    The rods of a quarter split the right angle into ``h - 1`` gaps (``h = (n + 1) / 2``); a
    step that is a fair fraction of a gap with 10 rods (``h - 1 = 2``) reorders the rods (GC5,
    GC6) or pushes the outer ones off the footprint (GC4) in almost every sample with 26 rods, so
    the step shrinks with the gap: ``sigma0 * 2 / (h - 1)``.
    """
    return float(sigma0) * 2.0 / (half_count(n) - 1)


def default_settings(optimizer: OptimizerName) -> GASettings | CMAESSettings:
    """Settings of a design run given none: :meth:`GASettings.default` for the GA, and for
    CMA-ES :class:`CMAESSettings` with ``sigma0 = DESIGN_SIGMA0`` (the step for 10 rods, scaled
    to the rod count by the run)."""
    if optimizer not in OPTIMIZERS:
        raise ValueError(f"unknown optimizer {optimizer!r} (valid: {', '.join(OPTIMIZERS)})")
    return GASettings.default() if optimizer == "ga" else CMAESSettings(sigma0=DESIGN_SIGMA0)


def optimizer_settings(optimizer: OptimizerName, n: int, ga_settings, cmaes_settings):
    """The optimiser's settings; the CMA-ES step scaled to the rod count
    (:func:`rod_scaled_sigma0`), so that the run records the step it used."""
    defaults = default_settings(optimizer)
    if optimizer == "ga":
        return ga_settings or defaults
    settings = cmaes_settings or defaults
    return replace(settings, sigma0=rod_scaled_sigma0(settings.sigma0, n))


def start_genes(target: Target, n: int, reading, start: StartPoint | np.ndarray) -> np.ndarray:
    """The chromosome a search starts from: the area-based initial guess (eqs. 19-20), the
    paper's Table 2 design, or a given chromosome (e.g. another run's design); ValueError for
    a target or rod count the paper has no design for, or a chromosome of the wrong length."""
    if not isinstance(start, str):
        genes = np.asarray(start, dtype=float)
        count = len(gene_names(n, target.symmetric))
        if genes.shape != (count,) or not np.all(np.isfinite(genes)):
            raise ValueError(
                f"start: a chromosome of {target.name!r} with {2 * n} rods has {count} finite "
                f"genes ({', '.join(gene_names(n, target.symmetric))}), got {genes.tolist()}"
            )
        return genes
    if start == "initial":
        return initial_genes(target, n, reading)
    if start != "paper":
        raise ValueError(f"start: unknown start {start!r} (valid: {', '.join(START_POINTS)})")
    if (
        n != 5
        or target.kind not in PAPER_TARGETS
        or target.params != paper_target(target.kind).params
    ):
        raise ValueError(
            f"start 'paper': the paper's Table 2 designs are for its four targets with their "
            f"parameters and 10 rods; target {target.name!r} is a {target.kind} with "
            f"{2 * n} rods"
        )
    return paper_design(target.kind, reading).genes


def resume_history(out, overwrite: bool, config: str) -> tuple[list, bytes | None]:
    """Records and state of an existing history ``out`` of this run ``config`` (JSON), none
    for a fresh run; ValueError for a history of another configuration (unless
    ``overwrite``, which deletes it) or an unreadable one."""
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

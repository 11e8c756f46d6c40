"""One function per pipeline job: initial guess, inverse design, reference re-simulation and
the paper's Table 2 designs, each returning the dataset the job writes."""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path

import numpy as np
import xarray as xr

from gridshell.design.design import Design, paper_design
from gridshell.design.genes import rods_per_direction
from gridshell.design.initial_guess import initial_genes
from gridshell.io import simulation_dataset
from gridshell.optimize.evaluation import FitnessSettings, check_design, check_result
from gridshell.optimize.history import best_path
from gridshell.optimize.outcome import DesignOutcome
from gridshell.optimize.run import run_design
from gridshell.pipeline.config import (
    Run,
    certify_settings,
    cmaes_settings,
    fitness_settings,
    ga_settings,
    reference_settings,
    refine_settings,
    run_params,
    search,
    target,
)
from gridshell.simulation import simulate


def partial_history(folder, run: Run, params: str) -> Path:
    """Working history of ``run`` with settings ``params``: kept outside the declared outputs
    so that an interrupted job (whose outputs Snakemake deletes) resumes from it."""
    digest = hashlib.sha256(params.encode()).hexdigest()[:12]
    return Path(folder) / f"{run.stem}-{digest}.nc"


def design_job(
    config: Mapping,
    run: Run,
    history_out,
    partial_dir,
    workers: int,
    progress=None,
    start_file=None,
) -> DesignOutcome:
    """Inverse design of ``run``: resumes its partial history if one exists, then moves the
    history and the final design's dataset to ``history_out`` and its ``best_path``.
    ``start_file``: the final design's dataset of the run it starts from
    (:func:`~gridshell.pipeline.config.start_design`), when it starts from one."""
    s = search(config, run.target, run.rods)
    start = s["start"]
    if isinstance(start, Mapping):
        if start_file is None:
            raise ValueError(f"{run.stem} starts from the design of {start['design_of']!r}")
        with xr.open_dataset(start_file) as ds:
            start = ds["genes"].values.copy()
    work = partial_history(partial_dir, run, run_params(config, run))
    work.parent.mkdir(parents=True, exist_ok=True)
    outcome = run_design(
        target(config, run.target),
        run.n,
        run.optimizer,
        seed=run.seed,
        workers=workers,
        out=work,
        refine=s["refine"],
        ga_settings=ga_settings(s),
        cmaes_settings=cmaes_settings(s),
        fitness_settings=fitness_settings(s),
        progress=progress,
        refine_settings=refine_settings(s),
        certify=s["certify"],
        certify_settings=certify_settings(config, s),
        start=start,
        local_start_iterations=s["local_start_iterations"],
    )
    os.replace(best_path(work), best_path(history_out))
    os.replace(work, history_out)
    return outcome


def initial_dataset(config: Mapping, name: str, rods: int) -> xr.Dataset:
    """Simulation dataset of the area-based initial chromosome (eqs. 19-20) of target
    ``name`` with ``rods`` rods, at search fidelity."""
    t, fitness = target(config, name), fitness_settings(search(config, name, rods))
    n = rods_per_direction(rods)
    design = Design(
        t, n, initial_genes(t, n, fitness.final_angle_reading), fitness.final_angle_reading
    )
    ds = simulation_dataset(simulate(design, fitness.simulation), design, fitness.simulation)
    ds.attrs["role"] = "initial guess (eqs. 19-20)"
    return ds


def _verdict(design: Design, result, fitness: FitnessSettings) -> str:
    """The search's Fig. 8 verdict on a simulated design: "ok" or the first failed check."""
    rejected = check_design(design, fitness)
    return (rejected or check_result(result, fitness)).reason


def _checked_simulation(design: Design, config: Mapping, name: str) -> xr.Dataset:
    """``design`` simulated at reference fidelity; attribute ``fitness_check`` holds the
    verdict of the search's Fig. 8 checks at that fidelity."""
    fitness = fitness_settings(search(config, name, 2 * design.n))
    settings = reference_settings(config, fitness.simulation.section)
    result = simulate(design, settings)
    ds = simulation_dataset(result, design, settings)
    ds.attrs["fitness_check"] = _verdict(
        design, result, replace(fitness, simulation=settings, reject_loops=True)
    )
    return ds


def reference_dataset(config: Mapping, run: Run, history: xr.Dataset) -> xr.Dataset:
    """Re-simulation of the final design of ``history`` at reference fidelity
    (``config["reference"]``), with the run's identity in the attributes."""
    fitness = fitness_settings(search(config, run.target, run.rods))
    design = Design(
        target(config, run.target), run.n, history.final_genes.values, fitness.final_angle_reading
    )
    ds = _checked_simulation(design, config, run.target)
    ds.attrs |= {
        "role": "final design at reference fidelity",
        "optimizer": run.optimizer,
        "seed": np.int64(run.seed),
        "search_fitness": float(history.final_fitness),
        "search_settings": run_params(config, run),
    }
    return ds


def table2_dataset(config: Mapping, name: str) -> xr.Dataset:
    """The paper's Table 2 design of target ``name`` at reference fidelity, checked as ours;
    attributes ``search_fitness`` and ``search_fitness_check`` give its eq. (22) fitness and
    verdict at the search fidelity of the 10-rod run, where our optimiser competed with it."""
    fitness = fitness_settings(search(config, name, 10))
    design = paper_design(target(config, name).kind, fitness.final_angle_reading)
    ds = _checked_simulation(design, config, name)
    at_search = simulate(design, fitness.simulation)
    ds.attrs |= {
        "role": "paper's Table 2 design at reference fidelity",
        "search_fitness": at_search.fit.measured(fitness.measure),
        "search_fitness_check": _verdict(design, at_search, fitness),
    }
    return ds

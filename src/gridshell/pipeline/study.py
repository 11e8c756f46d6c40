"""A study as configured for the pipeline: targets × rod counts × optimizers × seeds.

The Snakemake workflow (``Snakefile``, ``workflow/``) validates its config against
``workflow/schemas/config.schema.yaml`` and then calls :func:`check_config`, which builds every
target and settings object once so that a bad formula, rod count or setting stops the run
before any job starts, naming the config key. Workflow scripts turn the same config into
library objects with the functions below; ``config/README.md`` explains every key.
"""

from __future__ import annotations

import contextlib
import copy
import hashlib
import os
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import xarray as xr

from gridshell.design.constraints import ConstraintSettings
from gridshell.design.design import Design, paper_design
from gridshell.design.genes import rods_per_direction
from gridshell.design.initial_guess import initial_genes
from gridshell.io.datasets import simulation_dataset, to_json
from gridshell.optimize.cmaes import CMAESSettings
from gridshell.optimize.evaluation import FitnessSettings, check_design, check_result
from gridshell.optimize.ga import GASettings
from gridshell.optimize.history import best_path
from gridshell.optimize.refine import RefineSettings
from gridshell.optimize.run import OPTIMIZERS, DesignOutcome, run_design
from gridshell.simulation.simulate import SimulationSettings, simulate
from gridshell.surfaces.targets import PAPER_TARGETS, Target, paper_target, target_from_config


class ConfigError(ValueError):
    """A config value the library rejects; the message starts with the config key."""


@dataclass(frozen=True)
class Run:
    """One inverse-design run: target name, total rod count, optimizer and seed."""

    target: str
    rods: int
    optimizer: str
    seed: int

    @property
    def n(self) -> int:
        """Rods per direction."""
        return rods_per_direction(self.rods)

    @property
    def stem(self) -> str:
        """File stem used for every output of the run."""
        return f"{self.target}_{self.rods}_{self.optimizer}_s{self.seed}"


def deep_merge(base: Mapping, override: Mapping) -> dict:
    """``base`` with ``override`` merged in, nested mappings merged key by key."""
    out = copy.deepcopy(dict(base))
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def target(config: Mapping, name: str) -> Target:
    """The target ``name`` of ``config["targets"]``."""
    return target_from_config(name, config["targets"][name]["surface"])


def search(config: Mapping, name: str, rods: int) -> dict:
    """Search settings of target ``name`` with ``rods`` rods: ``config["search"]``, then the
    target's ``search`` overrides, then those of its ``search_by_rods`` entries listing
    ``rods``."""
    spec = config["targets"][name]
    merged = deep_merge(config["search"], spec.get("search", {}))
    for entry in spec.get("search_by_rods", []):
        if rods in entry["rods"]:
            merged = deep_merge(merged, entry["search"])
    return merged


def optimizers(config: Mapping, name: str) -> list[str]:
    """Optimizers run for target ``name`` (its own list, else ``config["optimizers"]``)."""
    return list(config["targets"][name].get("optimizers", config["optimizers"]))


def selected_targets(config: Mapping) -> list[str]:
    """Targets to run: ``config["run_targets"]``, or every target when it is null."""
    chosen = config.get("run_targets")
    return list(config["targets"]) if chosen is None else list(chosen)


def runs(config: Mapping) -> list[Run]:
    """Every inverse-design run of the study, in config order."""
    return [
        Run(name, rods, opt, seed)
        for name in selected_targets(config)
        for rods in config["targets"][name]["rods"]
        for opt in optimizers(config, name)
        for seed in config["seeds"]
    ]


def fitness_settings(search_config: Mapping) -> FitnessSettings:
    """Fitness checks and search-fidelity simulation from ``search.fitness``."""
    f = search_config["fitness"]
    return FitnessSettings(
        strain_limit=f["strain_limit"],
        require_stable=f["require_stable"],
        constraints=ConstraintSettings(radius_bounds=tuple(f["radius_bounds"])),
        simulation=SimulationSettings(nodes_per_cell=f["nodes_per_cell"]),
        final_angle_reading=f["final_angle_reading"],
        graded=f["graded"],
        shape_penalty_weight=f["shape_penalty_weight"],
    )


def ga_settings(search_config: Mapping) -> GASettings:
    return GASettings(**search_config["ga"])


def cmaes_settings(search_config: Mapping) -> CMAESSettings:
    return CMAESSettings(**search_config["cmaes"])


def refine_settings(search_config: Mapping) -> RefineSettings:
    return RefineSettings(**search_config["refinement"])


def reference_settings(config: Mapping) -> SimulationSettings:
    """Settings of the forward re-simulation of the final designs (``config["reference"]``)."""
    r = config["reference"]
    return SimulationSettings(
        solver=r["solver"],
        nodes_per_cell=r["nodes_per_cell"],
        snapshots=tuple(float(s) for s in r["snapshots"]),
        smallest_eigenvalue=r["eigenvalue"],
    )


def _checked(key: str, build, *args):
    """``build(*args)``, with a failure re-raised as a ConfigError naming ``key``."""
    try:
        return build(*args)
    except (ValueError, TypeError, KeyError) as exc:
        raise ConfigError(f"config key {key}: {exc}") from None


def check_config(config: Mapping) -> None:
    """Build every target and settings object of ``config``; ConfigError naming the key."""
    if not config["targets"]:
        raise ConfigError("config key targets: at least one target is needed")
    unknown = [name for name in selected_targets(config) if name not in config["targets"]]
    if unknown:
        raise ConfigError(
            f"config key run_targets: unknown targets {unknown} "
            f"(defined: {', '.join(config['targets'])})"
        )
    for name, spec in config["targets"].items():
        key = f"targets.{name}"
        _checked(f"{key}.surface", target, config, name)
        for i, rods in enumerate(spec["rods"]):
            _checked(f"{key}.rods[{i}]", rods_per_direction, rods)
        for opt in optimizers(config, name):
            if opt not in OPTIMIZERS:
                raise ConfigError(
                    f"config key {key}.optimizers: unknown optimizer {opt!r} "
                    f"(valid: {', '.join(OPTIMIZERS)})"
                )
        for i, entry in enumerate(spec.get("search_by_rods", [])):
            stray = sorted(set(entry["rods"]) - set(spec["rods"]))
            if stray:
                raise ConfigError(
                    f"config key {key}.search_by_rods[{i}].rods: {stray} are not "
                    f"among the target's rods {spec['rods']}"
                )
        for rods in spec["rods"]:
            s = search(config, name, rods)
            where = (
                f"{key}.search_by_rods"
                if "search_by_rods" in spec
                else f"{key}.search"
                if "search" in spec
                else "search"
            )
            where = f"{where} ({rods} rods)"
            _checked(f"{where}.fitness", fitness_settings, s)
            _checked(f"{where}.ga", ga_settings, s)
            _checked(f"{where}.cmaes", cmaes_settings, s)
            _checked(f"{where}.refinement", refine_settings, s)
    _checked("reference", reference_settings, config)


def run_params(config: Mapping, run: Run) -> str:
    """Canonical JSON of everything that determines ``run`` (a Snakemake param: a change
    re-runs only this run's chain)."""
    return to_json(
        {
            "surface": config["targets"][run.target]["surface"],
            "search": {
                k: v for k, v in search(config, run.target, run.rods).items() if k != "threads"
            },
        }
    )


def partial_history(folder, run: Run, params: str) -> Path:
    """Working history of ``run`` with settings ``params``: kept outside the declared outputs
    so that an interrupted job (whose outputs Snakemake deletes) resumes from it."""
    digest = hashlib.sha256(params.encode()).hexdigest()[:12]
    return Path(folder) / f"{run.stem}-{digest}.nc"


def design_run(
    config: Mapping, run: Run, history_out, partial_dir, workers: int, progress=None
) -> DesignOutcome:
    """Inverse design of ``run``: resumes its partial history if one exists, then moves the
    history and the final design's dataset to ``history_out`` and its ``best_path``."""
    s = search(config, run.target, run.rods)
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
    settings = reference_settings(config)
    result = simulate(design, settings)
    ds = simulation_dataset(result, design, settings)
    ds.attrs["fitness_check"] = _verdict(design, result, replace(fitness, simulation=settings))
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


def table2_targets(config: Mapping) -> list[str]:
    """Selected targets that are paper targets with the paper's parameters and a 10-rod run:
    the paper's own Table 2 design is re-simulated beside ours."""

    def is_paper(name: str) -> bool:
        t = target(config, name)
        return t.kind in PAPER_TARGETS and t.params == paper_target(t.kind).params

    return [
        name
        for name in selected_targets(config)
        if 10 in config["targets"][name]["rods"] and is_paper(name)
    ]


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
        "search_fitness": float(at_search.error.fitness),
        "search_fitness_check": _verdict(design, at_search, fitness),
    }
    return ds


@contextlib.contextmanager
def logged(path):
    """Send stdout and stderr (Python level) to the file ``path`` inside the block."""
    with open(path, "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
        yield log

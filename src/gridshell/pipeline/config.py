"""The study as configured for the pipeline: targets × rod counts × optimizers × seeds.

The Snakemake workflow (``Snakefile``, ``workflow/``) validates its config against
``workflow/schemas/config.schema.yaml`` and then calls :func:`check_config`, which builds every
target and settings object once so that a bad formula, rod count or setting stops the run
before any job starts, naming the config key. The functions below turn the same config into
library objects; ``config/README.md`` explains every key.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass, replace

from gridshell.design.constraints import ConstraintSettings
from gridshell.design.genes import rods_per_direction
from gridshell.io import to_json
from gridshell.mechanics.presets import rod_section
from gridshell.mechanics.section import Section
from gridshell.mechanics.stresses import least_curvature, least_utilisation
from gridshell.optimize.certify import CertifySettings
from gridshell.optimize.cmaes import CMAESSettings
from gridshell.optimize.evaluation import FitnessSettings
from gridshell.optimize.ga import GASettings
from gridshell.optimize.refine import RefineSettings
from gridshell.optimize.run_settings import OPTIMIZERS, start_genes
from gridshell.simulation import SimulationSettings
from gridshell.solvers.static import StaticSettings
from gridshell.surfaces import PAPER_TARGETS, Target, paper_target, target_from_config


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
    """Fitness checks and search-fidelity simulation from ``search.fitness`` (its ``rod``:
    :func:`gridshell.mechanics.presets.rod_section`)."""
    f = search_config["fitness"]
    return FitnessSettings(
        strain_limit=f["strain_limit"],
        require_stable=f["require_stable"],
        constraints=ConstraintSettings(radius_bounds=tuple(f["radius_bounds"])),
        simulation=SimulationSettings(
            nodes_per_cell=f["nodes_per_cell"],
            section=rod_section(f["rod"]),
            static=StaticSettings(max_total_iterations=f["max_total_iterations"]),
        ),
        final_angle_reading=f["final_angle_reading"],
        graded=f["graded"],
        shape_penalty_weight=f["shape_penalty_weight"],
        measure=f["measure"],
        utilisation_limit=f["utilisation_limit"],
        reject_loops=f["reject_loops"],
    )


def ga_settings(search_config: Mapping) -> GASettings:
    return GASettings(**search_config["ga"])


def cmaes_settings(search_config: Mapping) -> CMAESSettings:
    return CMAESSettings(**search_config["cmaes"])


def refine_settings(search_config: Mapping) -> RefineSettings:
    return RefineSettings(**search_config["refinement"])


def certify_settings(config: Mapping, search_config: Mapping) -> CertifySettings:
    """Certification at the reference resolution (``search.certification``): the reference
    re-simulation's settings for the run's rod, without its snapshots and eigenvalue (they do
    not change the equilibrium)."""
    section = fitness_settings(search_config).simulation.section
    simulation = replace(
        reference_settings(config, section), snapshots=(), smallest_eigenvalue=False
    )
    return CertifySettings(simulation=simulation, **search_config["certification"])


def reference_settings(config: Mapping, section: Section | None = None) -> SimulationSettings:
    """Settings of the forward re-simulation of the final designs (``config["reference"]``)
    for rods of ``section`` (that of the run's search; default the paper's rod)."""
    r = config["reference"]
    return SimulationSettings(
        solver=r["solver"],
        nodes_per_cell=r["nodes_per_cell"],
        coarse_nodes_per_cell=r["coarse_nodes_per_cell"],
        snapshots=tuple(float(s) for s in r["snapshots"]),
        smallest_eigenvalue=r["eigenvalue"],
        section=section or Section(),
        static=StaticSettings(max_total_iterations=r["max_total_iterations"]),
    )


def _checked(key: str, build, *args):
    """``build(*args)``, with a failure re-raised as a ConfigError naming ``key``."""
    try:
        return build(*args)
    except (ValueError, TypeError, KeyError) as exc:
        raise ConfigError(f"config key {key}: {exc}") from None


def _check_rod_carries_target(key: str, fitness: FitnessSettings, t: Target) -> None:
    """With a utilisation limit: refuse a rod that no shape fitting ``t`` can leave within it
    (:func:`gridshell.mechanics.stresses.least_utilisation`)."""
    limit, section = fitness.utilisation_limit, fitness.simulation.section
    if limit is None:
        return
    bound = least_utilisation(section, t)
    if bound > limit:
        raise ConfigError(
            f"config key {key}: the rod ({section.describe()}) cannot carry the bending of "
            f"target {t.name!r}: every rod on it bends to at least {least_curvature(t):.3g} /m, "
            f"so its utilisation is at least {bound:.3g}, above utilisation_limit {limit:g}"
        )


def start_design(config: Mapping, run: Run) -> Run | None:
    """The run whose final design ``run`` starts from (``search.start: {design_of: NAME}``:
    target NAME with the same rods, optimizer and seed), or None."""
    start = search(config, run.target, run.rods)["start"]
    if not isinstance(start, Mapping):
        return None
    return Run(start["design_of"], run.rods, run.optimizer, run.seed)


def _check_start_design(key: str, config: Mapping, name: str, rods: int) -> None:
    """ConfigError unless the target that target ``name`` with ``rods`` rods starts from is
    run with those rods and every optimizer of ``name``, has genes of the same kind, and
    starts from no design itself."""
    other = search(config, name, rods)["start"]["design_of"]
    if other == name or other not in selected_targets(config):
        raise ConfigError(
            f"config key {key}: {other!r} must be another target of the study "
            f"(run: {', '.join(selected_targets(config))})"
        )
    spec = config["targets"][other]
    missing = sorted(set(optimizers(config, name)) - set(optimizers(config, other)))
    if rods not in spec["rods"] or missing:
        raise ConfigError(
            f"config key {key}: target {other!r} must be designed with {rods} rods and "
            f"optimizers {optimizers(config, name)}; it has rods {spec['rods']} and "
            f"optimizers {optimizers(config, other)}"
        )
    if target(config, other).symmetric != target(config, name).symmetric:
        raise ConfigError(
            f"config key {key}: target {other!r} has other genes than {name!r} (one "
            f"circular boundary, the other elliptic), so its design cannot start the search"
        )
    if isinstance(search(config, other, rods)["start"], Mapping):
        raise ConfigError(
            f"config key {key}: target {other!r} starts from a design itself; start from "
            f"a target that starts from 'initial' or 'paper'"
        )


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
            fitness = _checked(f"{where}.fitness", fitness_settings, s)
            _check_rod_carries_target(f"{where}.fitness.rod", fitness, target(config, name))
            if isinstance(s["start"], Mapping):
                _check_start_design(f"{where}.start.design_of", config, name, rods)
            else:
                _checked(
                    f"{where}.start",
                    start_genes,
                    target(config, name),
                    rods_per_direction(rods),
                    fitness.final_angle_reading,
                    s["start"],
                )
            _checked(f"{where}.ga", ga_settings, s)
            _checked(f"{where}.cmaes", cmaes_settings, s)
            _checked(f"{where}.refinement", refine_settings, s)
            _checked(f"{where}.certification", certify_settings, config, s)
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

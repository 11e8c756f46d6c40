"""``workflow/schemas/config.schema.yaml`` against the settings it configures, key by key.

For every settings section of the schema: each key names a field of the dataclass the pipeline
builds from it (``gridshell.pipeline.config``), each field has a key or a reason listed here
for having none, the key's type and choices are those of the field, and its default is the
value a design run uses when it is given no settings. Then the shipped configs validate.
"""

from __future__ import annotations

import copy
import dataclasses
import inspect
import types
import typing
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml
from snakemake.utils import validate
from snakemake_interface_common.exceptions import WorkflowError

from gridshell import pipeline
from gridshell.mechanics.presets import PRESETS
from gridshell.mechanics.section import SHAPES
from gridshell.mechanics.section import Section as RodSection
from gridshell.optimize.certify import CertifySettings
from gridshell.optimize.evaluation import FitnessSettings
from gridshell.optimize.ga import GASettings
from gridshell.optimize.refine import RefineSettings
from gridshell.optimize.run import run_design
from gridshell.optimize.run_settings import OPTIMIZERS, OptimizerName, default_settings
from gridshell.simulation import SimulationSettings
from gridshell.solvers.static import StaticSettings

ROOT = Path(__file__).resolve().parents[2]
SCHEMA_FILE = ROOT / "workflow" / "schemas" / "config.schema.yaml"
SCHEMA = yaml.safe_load(SCHEMA_FILE.read_text())
SEARCH = SCHEMA["properties"]["search"]["properties"]
CONFIG = ROOT / "config"

#: Forward-simulation fields no config sets: the library's values (validated by the accuracy
#: study) hold for the search and the reference runs alike.
SOLVER_INTERNALS = {
    "model": "the model is chosen per design ('auto'), not per study",
    "min_end_fraction": "meshing detail of the rod ends",
    "bias_gravity": "the bias that selects the upward buckling branch",
    "force_rtol": "Newton tolerance of the static solver",
    "max_iterations": "Newton iteration limit",
    **{
        f"static.{f.name}": "continuation settings of the static solver"
        for f in dataclasses.fields(StaticSettings)
        if f.name != "max_total_iterations"
    },
    "dynamic": "time stepping of the dynamic solver",
    "symmetry": "symmetry reduction is exact ('auto'), not a modelling choice",
    "joint": "the paper's shared-node joints (the solver study compares the others)",
    "spring_stiffness": "only used by spring joints",
    "coarse_nodes_per_cell": "nested coarse-to-fine solves are a library option for now",
}

STUDY_ROD = (
    "the study's rod is the paper-rod preset (the paper's rod with the study's strain limit as "
    "its strength); the library's Section() has no strength"
)
GC5_SPACING = "the paper's GC5 spacing (L_theta, L_Ftheta); the study does not vary it"


@dataclasses.dataclass(frozen=True)
class Section:
    """A settings object of the schema (dotted ``key``) and what it builds.

    ``defaults``: the settings a run uses when given none (the library's truth); ``renamed``:
    schema key -> dotted field path where the two differ; ``unconfigured``: dotted field path
    -> why no key sets it; ``study_defaults``: schema key -> why its default deliberately
    differs from ``defaults``.
    """

    key: str
    defaults: object
    renamed: dict[str, str] = dataclasses.field(default_factory=dict)
    unconfigured: dict[str, str] = dataclasses.field(default_factory=dict)
    study_defaults: dict[str, str] = dataclasses.field(default_factory=dict)

    @property
    def properties(self) -> dict:
        node = SCHEMA
        for part in self.key.split("."):
            node = node["properties"][part]
        return node["properties"]

    def path(self, key: str) -> str:
        return self.renamed.get(key, key)


SECTIONS = [
    Section(
        "search.fitness",
        FitnessSettings(),
        renamed={
            "nodes_per_cell": "simulation.nodes_per_cell",
            "radius_bounds": "constraints.radius_bounds",
            "rod": "simulation.section",
            "max_total_iterations": "simulation.static.max_total_iterations",
        },
        unconfigured={
            "constraints.angle_bounds": "the angle genes span the quarter [0, pi/2] by geometry",
            "constraints.min_angle_gap": GC5_SPACING,
            "constraints.min_final_angle_gap": GC5_SPACING,
            "constraints.tolerance": "round-off allowance of the GC equalities",
            "simulation.solver": "the search solves statically; `reference` picks its own solver",
            "simulation.snapshots": "search simulations record no buckling sequence",
            "simulation.smallest_eigenvalue": "search simulations skip the eigenvalue's cost",
            **{f"simulation.{name}": why for name, why in SOLVER_INTERNALS.items()},
        },
        study_defaults={"rod": STUDY_ROD},
    ),
    # A design run given no optimizer settings uses default_settings(): the GA's engineering
    # default (GASettings.default(), not the paper-sized field defaults) and CMA-ES with
    # DESIGN_SIGMA0 (not CMAESSettings' generic 0.25).
    Section("search.ga", default_settings("ga")),
    Section("search.cmaes", default_settings("cmaes")),
    Section("search.refinement", RefineSettings()),
    Section(
        "search.certification",
        CertifySettings(),
        unconfigured={"simulation": "the reference resolution: config key reference"},
    ),
    Section(
        "reference",
        SimulationSettings(),
        renamed={
            "eigenvalue": "smallest_eigenvalue",
            "max_total_iterations": "static.max_total_iterations",
        },
        unconfigured={k: v for k, v in SOLVER_INTERNALS.items() if k != "coarse_nodes_per_cell"}
        | {"section": "the rod of the run's search.fitness.rod"},
        study_defaults={
            "coarse_nodes_per_cell": "the reference solve is nested from the search resolution "
            "(4): the branch the search saw, at a fraction of the plain continuation's cost",
            "nodes_per_cell": "reference fidelity, 32 edges per cell (the accuracy study's "
            "choice: <= 1 mm, <= 1 % fitness error); the dataclass default is search fidelity",
            "snapshots": "the reference run records the buckling sequence the figures draw",
            "eigenvalue": "the reference run reports the stability margin",
        },
    ),
]
IDS = [s.key for s in SECTIONS]

#: ``search`` keys that are arguments of run_design rather than settings fields.
RUN_ARGUMENTS = {
    "refine": "refine",
    "certify": "certify",
    "threads": "workers",
    "start": "start",
    "local_start_iterations": "local_start_iterations",
}
#: Run arguments whose config value the pipeline turns into another type, and how.
RUN_ARGUMENT_CONVERSIONS = {
    "start": ({"object"}, {"array"}, "{design_of: NAME} is read as that design's chromosome"),
}
RUN_STUDY_DEFAULTS = {
    "certify": "the study certifies every design at the reference resolution; run_design only "
    "when asked",
    "local_start_iterations": "the study starts every search from SLSQP's local optimum at the "
    "search resolution; run_design, like the paper, from the start chromosome itself",
}

JSON_TYPES = {
    bool: "boolean",
    int: "integer",
    float: "number",
    str: "string",
    type(None): "null",
    tuple: "array",
    list: "array",
    np.ndarray: "array",
}


def hint(owner, path: str):
    """Annotation of the dotted field ``path`` of the dataclass or function ``owner``."""
    *parents, name = path.split(".")
    for parent in parents:
        owner = typing.get_type_hints(owner)[parent]
    return typing.get_type_hints(owner)[name]


def json_types(annotation) -> set[str]:
    """JSON types a value of ``annotation`` can have (a settings dataclass: an object)."""
    if dataclasses.is_dataclass(annotation):
        return {"object"}
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        return set().union(*(json_types(a) for a in typing.get_args(annotation)))
    if origin is typing.Literal:
        return {JSON_TYPES[type(a)] for a in typing.get_args(annotation)}
    return {JSON_TYPES[origin or annotation]}


def schema_types(prop: dict) -> set[str]:
    if "$ref" in prop:  # "#/definitions/<name>"
        prop = SCHEMA["definitions"][prop["$ref"].rsplit("/", 1)[1]]
    if "oneOf" in prop:
        return set().union(*(schema_types(p) for p in prop["oneOf"]))
    kind = prop["type"]
    return {kind} if isinstance(kind, str) else set(kind)


def family(value):
    """The JSON type of ``value``, item by item for sequences (bool, int and float apart)."""
    if isinstance(value, (list, tuple)):
        return ("array", tuple(family(v) for v in value))
    return JSON_TYPES[type(value)]


def plain(value):
    """``value`` with lists as tuples, for comparing a YAML default with a field value."""
    return tuple(plain(v) for v in value) if isinstance(value, (list, tuple)) else value


def attribute(obj, path: str):
    for name in path.split("."):
        obj = getattr(obj, name)
    return obj


def field_paths(cls, mapped: set[str], prefix: str = "") -> set[str]:
    """Dotted paths of the fields of ``cls``; a dataclass field that a mapped path enters is
    replaced by its own fields."""
    hints = typing.get_type_hints(cls)
    paths = set()
    for f in dataclasses.fields(cls):
        path = prefix + f.name
        if any(m.startswith(path + ".") for m in mapped):
            paths |= field_paths(hints[f.name], mapped, path + ".")
        else:
            paths.add(path)
    return paths


@pytest.mark.parametrize("section", SECTIONS, ids=IDS)
def test_every_key_is_a_field_and_every_field_has_a_key_or_a_reason(section):
    mapped = {section.path(key) for key in section.properties}
    fields = field_paths(type(section.defaults), mapped)
    assert not mapped - fields, f"{section.key}: schema keys that are no field"
    assert not mapped & set(section.unconfigured), f"{section.key}: listed but configurable"
    assert not set(section.unconfigured) - fields, f"{section.key}: listed but no field"
    missing = fields - mapped - set(section.unconfigured)
    assert not missing, f"{section.key}: fields with neither a schema key nor a listed reason"
    assert set(section.renamed) <= set(section.properties)


@pytest.mark.parametrize("section", SECTIONS, ids=IDS)
def test_key_types_and_choices_are_those_of_the_fields(section):
    owner = type(section.defaults)
    for key, prop in section.properties.items():
        annotation = hint(owner, section.path(key))
        assert schema_types(prop) == json_types(annotation), f"{section.key}.{key}"
        if "enum" in prop:  # an option string: a Literal field with the same choices
            name = f"{section.key}.{key}"
            assert typing.get_origin(annotation) is typing.Literal, (
                f"{name} is a plain {annotation}"
            )
            assert tuple(prop["enum"]) == typing.get_args(annotation), name


@pytest.mark.parametrize("section", SECTIONS, ids=IDS)
def test_schema_defaults_are_the_library_defaults(section):
    assert set(section.study_defaults) <= set(section.properties)
    for key, prop in section.properties.items():
        name = f"{section.key}.{key}"
        default = prop["default"]
        jsonschema.Draft202012Validator(prop | {"definitions": SCHEMA["definitions"]}).validate(
            default
        )
        library = attribute(section.defaults, section.path(key))
        if key in section.study_defaults:
            assert plain(default) != plain(library), f"{name} is listed as differing but agrees"
            continue
        assert plain(default) == plain(library), f"{name}: schema {default!r}, library {library!r}"
        assert family(default) == family(library), f"{name}: {default!r} vs {library!r}"


def test_search_keys_are_the_sections_and_the_design_run_arguments():
    assert set(SEARCH) == {s.key.split(".")[1] for s in SECTIONS[:5]} | set(RUN_ARGUMENTS)
    parameters = inspect.signature(run_design).parameters
    for key, argument in RUN_ARGUMENTS.items():
        prop, library = SEARCH[key], parameters[argument].default
        config_only, library_only, _ = RUN_ARGUMENT_CONVERSIONS.get(key, (set(), set(), ""))
        library_types = json_types(hint(run_design, argument))
        assert schema_types(prop) - config_only == library_types - library_only, key
        if key in RUN_STUDY_DEFAULTS:
            assert prop["default"] != library, f"search.{key} is listed as differing but agrees"
        else:
            assert family(prop["default"]) == family(library) and prop["default"] == library


def test_overrides_take_the_keys_of_search():
    override = SCHEMA["definitions"]["search_override"]["properties"]
    assert set(override) == set(SEARCH)
    for name in ("fitness", "ga", "cmaes", "refinement", "certification"):
        assert override[name]["propertyNames"]["enum"] == list(SEARCH[name]["properties"]), name


def test_a_misspelt_override_key_is_refused_not_ignored():
    dome = {"surface": {"kind": "hemisphere"}, "rods": [10]}
    config = {"targets": {"dome": dome | {"search": {"fitness": {"strian_limit": 0.02}}}}}
    with pytest.raises(WorkflowError, match="'strian_limit' is not one of"):
        validate(config, str(SCHEMA_FILE))


def test_optimizer_choices_are_the_library_optimizers():
    choices = SCHEMA["definitions"]["optimizers"]["items"]["enum"]
    assert tuple(choices) == typing.get_args(OptimizerName) == tuple(OPTIMIZERS)


def load(name: str) -> dict:
    return yaml.safe_load((CONFIG / name).read_text())


def validated(config: dict) -> dict:
    """``config`` validated, with the schema's defaults filled in as Snakemake does."""
    config = copy.deepcopy(config)
    validate(config, str(SCHEMA_FILE))
    pipeline.check_config(config)
    return config


def test_a_config_without_settings_builds_the_library_defaults():
    config = validated({"targets": {"dome": {"surface": {"kind": "hemisphere"}, "rods": [10]}}})
    search = pipeline.search(config, "dome", 10)
    rod = PRESETS["paper-rod"].section
    assert pipeline.fitness_settings(search) == FitnessSettings(
        simulation=SimulationSettings(section=rod)
    )
    assert pipeline.ga_settings(search) == default_settings("ga")
    assert pipeline.cmaes_settings(search) == default_settings("cmaes")
    assert pipeline.refine_settings(search) == RefineSettings()
    reference = SimulationSettings(nodes_per_cell=32, coarse_nodes_per_cell=4)
    assert pipeline.reference_settings(config) == dataclasses.replace(
        reference, snapshots=(0.0, 0.1, 0.2, 1.0), smallest_eigenvalue=True
    )
    certification = pipeline.certify_settings(config, search)
    assert certification == CertifySettings(simulation=dataclasses.replace(reference, section=rod))


@pytest.mark.parametrize("name", ["config.yaml", "smoke.yaml"])
def test_shipped_configs_validate(name):
    validated(load(name))


def test_paper_config_merged_over_the_default_is_the_papers_ga():
    config = validated(pipeline.deep_merge(load("config.yaml"), load("paper.yaml")))
    assert pipeline.ga_settings(pipeline.search(config, "hemisphere", 10)) == GASettings.paper()


def test_rod_keys_are_the_preset_and_the_section_fields():
    rod = SCHEMA["definitions"]["rod"]["properties"]
    fields = {f.name: f for f in dataclasses.fields(RodSection)}
    assert set(rod) == {"preset"} | set(fields)
    assert tuple(rod["preset"]["enum"]) == tuple(PRESETS)
    assert tuple(rod["shape"]["enum"]) == SHAPES
    hints = typing.get_type_hints(RodSection)
    for key, prop in rod.items():
        if key != "preset":
            assert schema_types(prop) <= json_types(hints[key]), key
    assert SEARCH["fitness"]["properties"]["rod"]["default"] == {"preset": "paper-rod"}
    config = validated({"targets": {"dome": {"surface": {"kind": "gaussian"}, "rods": [10]}}})
    search = pipeline.search(config, "dome", 10)
    assert pipeline.fitness_settings(search).simulation.section == PRESETS["paper-rod"].section

# Config checks and the lists of outputs derived from the config.

import json

from gridshell import build as gridshell_build
from gridshell import pipeline
from gridshell.io import to_json

try:
    pipeline.check_config(config)
except pipeline.ConfigError as exc:
    raise WorkflowError(str(exc)) from None

RUNS = pipeline.runs(config)
RESULTS = "results"
FIGURE_KINDS = ["fitness", "footprint", "shell", "profiles", "snapshots"]


wildcard_constraints:
    target="[A-Za-z][A-Za-z0-9-]*",
    rods=r"\d+",
    optimizer="ga|cmaes",
    seed=r"\d+",
    ext="png|pdf",


def find_run(wildcards):
    """The configured run of these wildcards."""
    return pipeline.Run(
        wildcards.target, int(wildcards.rods), wildcards.optimizer, int(wildcards.seed)
    )


def run_params(wildcards):
    return pipeline.run_params(config, find_run(wildcards))


def surface_params(wildcards):
    return to_json(config["targets"][wildcards.target]["surface"])


def initial_params(wildcards):
    return to_json(
        {
            "surface": config["targets"][wildcards.target]["surface"],
            "fitness": pipeline.search(config, wildcards.target, int(wildcards.rods))[
                "fitness"
            ],
        }
    )


def table2_params(wildcards):
    """What the re-simulation and checks of a Table 2 design depend on (10 rods)."""
    return to_json(
        {
            "surface": config["targets"][wildcards.target]["surface"],
            "fitness": pipeline.search(config, wildcards.target, 10)["fitness"],
        }
    )


def start_design(wildcards):
    """The final design a run starts from (search.start.design_of), if it starts from one."""
    other = pipeline.start_design(config, find_run(wildcards))
    return {} if other is None else {"start": f"{RESULTS}/design/{other.stem}_best.nc"}


def search_threads(wildcards):
    return pipeline.search(config, wildcards.target, int(wildcards.rods))["threads"]


def stems():
    return [run.stem for run in RUNS]


def rod_study_targets():
    """Targets designed with more than one rod count (Fig. 15)."""
    return sorted(
        {r.target for r in RUNS if len(config["targets"][r.target]["rods"]) > 1}
    )


def rod_study_inputs(wildcards):
    """Reference datasets of the first optimizer and seed of every rod count of a target."""
    first = next(r for r in RUNS if r.target == wildcards.target)
    return [
        f"{RESULTS}/reference/{r.stem}.nc"
        for r in RUNS
        if r.target == first.target
        and r.optimizer == first.optimizer
        and r.seed == first.seed
    ]


def all_outputs():
    per_design = expand(
        f"{RESULTS}/figures/{{stem}}/{{kind}}.{{ext}}",
        stem=stems(),
        kind=FIGURE_KINDS,
        ext=["png", "pdf"],
    )
    studies = expand(
        f"{RESULTS}/figures/rod_study_{{target}}.{{ext}}",
        target=rod_study_targets(),
        ext=["png", "pdf"],
    )
    viewers = expand(f"{RESULTS}/viewer/{{stem}}.html", stem=stems())
    return [
        *per_design,
        *studies,
        *viewers,
        f"{RESULTS}/build/index.md",
        *expand(f"{RESULTS}/figures/optimizers.{{ext}}", ext=["png", "pdf"]),
        *expand(
            f"{RESULTS}/tables/{{name}}.{{fmt}}",
            name=["table2", "summary"],
            fmt=["csv", "md"],
        ),
    ]


def study_outputs():
    """Outputs of the studies switched on in ``config["studies"]``."""
    return [
        f"{RESULTS}/studies/{name}/{name}.{ext}"
        for name, mode in config["studies"].items()
        if mode != "none"
        for ext in ("nc", "png", "pdf")
    ]


def build_files_of_buildable_designs(wildcards):
    """Build files of the final designs that converged (known once build_status ran)."""
    with open(checkpoints.build_status.get().output[0]) as handle:
        buildable = {s["design"] for s in json.load(handle) if s["buildable"]}
    return [
        path
        for run in RUNS
        if run.stem in buildable
        for path in expand(
            rules.build_files.output.files,
            target=run.target,
            rods=run.rods,
            optimizer=run.optimizer,
            seed=run.seed,
        )
    ]

"""The Snakemake pipeline's library side: the config turned into library objects
(:mod:`.config`), one function per job (:mod:`.jobs`) and the jobs' log files (:mod:`.logs`).
Workflow scripts stay thin: they read the ``snakemake`` object and call these."""

from gridshell.pipeline.config import (
    ConfigError,
    Run,
    certify_settings,
    check_config,
    cmaes_settings,
    deep_merge,
    fitness_settings,
    ga_settings,
    optimizers,
    reference_settings,
    refine_settings,
    run_params,
    runs,
    search,
    selected_targets,
    start_design,
    table2_targets,
    target,
)
from gridshell.pipeline.jobs import (
    design_job,
    initial_dataset,
    partial_history,
    reference_dataset,
    table2_dataset,
)
from gridshell.pipeline.logs import job_log

__all__ = [
    "ConfigError",
    "Run",
    "certify_settings",
    "check_config",
    "cmaes_settings",
    "deep_merge",
    "design_job",
    "fitness_settings",
    "ga_settings",
    "initial_dataset",
    "job_log",
    "optimizers",
    "partial_history",
    "reference_dataset",
    "reference_settings",
    "refine_settings",
    "run_params",
    "runs",
    "search",
    "selected_targets",
    "start_design",
    "table2_dataset",
    "table2_targets",
    "target",
]

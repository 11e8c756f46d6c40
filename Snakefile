# Reproduce the gridshell study: snakemake -c2 (config/README.md explains the config).

from snakemake.utils import min_version, validate

min_version("9.0")


configfile: "config/config.yaml"


report: "workflow/report/workflow.rst"


validate(config, "workflow/schemas/config.schema.yaml")


include: "workflow/rules/common.smk"
include: "workflow/rules/initial.smk"
include: "workflow/rules/design.smk"
include: "workflow/rules/reference.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/tables.smk"
include: "workflow/rules/studies.smk"
include: "workflow/rules/build.smk"


rule all:
    default_target: True
    input:
        all_outputs(),
        study_outputs(),

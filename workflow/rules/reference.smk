rule reference_simulation:
    """Forward re-simulation of the final design at reference fidelity, with snapshots."""
    input:
        history=rules.inverse_design.output.history,
    output:
        f"{RESULTS}/reference/{{target}}_{{rods}}_{{optimizer}}_s{{seed}}.nc",
    params:
        surface=surface_params,
        reference=study.to_json(config["reference"]),
    log:
        f"{RESULTS}/logs/reference/{{target}}_{{rods}}_{{optimizer}}_s{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/reference/{{target}}_{{rods}}_{{optimizer}}_s{{seed}}.tsv"
    threads: 1
    resources:
        runtime=30,
        mem_mb=2000,
    conda:
        "../envs/gridshell.yaml"
    script:
        "../scripts/reference_simulation.py"


rule table2_reference:
    """The paper's own Table 2 design of a paper target, at the same reference fidelity."""
    output:
        f"{RESULTS}/reference/table2_{{target}}.nc",
    params:
        checks=table2_params,
        reference=study.to_json(config["reference"]),
    log:
        f"{RESULTS}/logs/reference/table2_{{target}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/reference/table2_{{target}}.tsv"
    threads: 1
    resources:
        runtime=10,
        mem_mb=2000,
    conda:
        "../envs/gridshell.yaml"
    script:
        "../scripts/table2_reference.py"

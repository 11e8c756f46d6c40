rule reference_simulation:
    """Forward re-simulation of the final design at reference fidelity, with snapshots."""
    input:
        history=rules.inverse_design.output.history,
    output:
        f"{RESULTS}/reference/{{target}}_{{rods}}_{{optimizer}}_s{{seed}}.nc",
    log:
        f"{RESULTS}/logs/reference/{{target}}_{{rods}}_{{optimizer}}_s{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/reference/{{target}}_{{rods}}_{{optimizer}}_s{{seed}}.tsv"
    conda:
        "../envs/gridshell.yaml"
    threads: 1
    resources:
        runtime=5,
        mem_mb=1250,
    params:
        surface=surface_params,
        reference=to_json(config["reference"]),
    script:
        "../scripts/reference_simulation.py"


rule table2_reference:
    """The paper's own Table 2 design of a paper target, at the same reference fidelity."""
    output:
        f"{RESULTS}/reference/table2_{{target}}.nc",
    log:
        f"{RESULTS}/logs/reference/table2_{{target}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/reference/table2_{{target}}.tsv"
    conda:
        "../envs/gridshell.yaml"
    threads: 1
    resources:
        runtime=5,
        mem_mb=1500,
    params:
        checks=table2_params,
        reference=to_json(config["reference"]),
    script:
        "../scripts/table2_reference.py"

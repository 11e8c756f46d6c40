rule inverse_design:
    """Inverse design (GA or CMA-ES, optional refinement); resumes an interrupted run."""
    input:
        unpack(start_design),
    output:
        history=f"{RESULTS}/design/{{target}}_{{rods}}_{{optimizer}}_s{{seed}}.nc",
        best=f"{RESULTS}/design/{{target}}_{{rods}}_{{optimizer}}_s{{seed}}_best.nc",
    log:
        f"{RESULTS}/logs/design/{{target}}_{{rods}}_{{optimizer}}_s{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/design/{{target}}_{{rods}}_{{optimizer}}_s{{seed}}.tsv"
    conda:
        "../envs/gridshell.yaml"
    threads: search_threads
    resources:
        runtime=15,
        mem_mb=lambda wildcards, threads: 1000 + 800 * threads,
    params:
        settings=run_params,
        partial_dir=f"{RESULTS}/design/partial",
    script:
        "../scripts/inverse_design.py"

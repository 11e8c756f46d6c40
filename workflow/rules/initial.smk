rule initial_guess:
    """Area-based initial chromosome (eqs. 19-20), simulated at search fidelity."""
    output:
        f"{RESULTS}/initial/{{target}}_{{rods}}.nc",
    log:
        f"{RESULTS}/logs/initial/{{target}}_{{rods}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/initial/{{target}}_{{rods}}.tsv"
    conda:
        "../envs/gridshell.yaml"
    threads: 1
    resources:
        runtime=5,
        mem_mb=750,
    params:
        settings=initial_params,
    script:
        "../scripts/initial_guess.py"

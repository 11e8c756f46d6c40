# Build files of every final design: cut list, exports (Rhino, OBJ, JSON, ParaView), viewer.


checkpoint build_status:
    """Which final designs converged (so can be built from), and why the others did not."""
    input:
        expand(f"{RESULTS}/reference/{{stem}}.nc", stem=stems()),
    output:
        f"{RESULTS}/build/status.json",
    log:
        f"{RESULTS}/logs/build/status.log",
    conda:
        "../envs/gridshell.yaml"
    threads: 1
    resources:
        runtime=5,
        mem_mb=1000,
    script:
        "../scripts/build_status.py"


rule build_files:
    """Cut list (CSV, Markdown) and exports of a final design that converged."""
    input:
        rules.reference_simulation.output[0],
    output:
        files=[
            f"{RESULTS}/build/{{target}}_{{rods}}_{{optimizer}}_s{{seed}}/{name}"
            for name in gridshell_build.design_file_names(
                "{target}_{rods}_{optimizer}_s{seed}"
            )
        ],
        snapshots=directory(
            f"{RESULTS}/build/{{target}}_{{rods}}_{{optimizer}}_s{{seed}}/"
            "{target}_{rods}_{optimizer}_s{seed}_snapshots"
        ),
    log:
        f"{RESULTS}/logs/build/{{target}}_{{rods}}_{{optimizer}}_s{{seed}}.log",
    conda:
        "../envs/gridshell.yaml"
    threads: 1
    resources:
        runtime=5,
        mem_mb=1000,
    script:
        "../scripts/build_files.py"


rule viewer:
    """Interactive 3D viewer of a final design (one self-contained HTML file)."""
    input:
        rules.reference_simulation.output[0],
    output:
        report(
            f"{RESULTS}/viewer/{{target}}_{{rods}}_{{optimizer}}_s{{seed}}.html",
            caption="../report/viewer.rst",
            category="Designs",
            subcategory="{target}, {rods} rods, {optimizer}, seed {seed}",
            labels={"figure": "viewer", "format": "html"},
        ),
    log:
        f"{RESULTS}/logs/build/{{target}}_{{rods}}_{{optimizer}}_s{{seed}}_viewer.log",
    conda:
        "../envs/gridshell.yaml"
    threads: 1
    resources:
        runtime=5,
        mem_mb=1000,
    script:
        "../scripts/viewer.py"


rule build_index:
    """Index of the build files: per design its files, or why there are none."""
    input:
        status=rules.build_status.output[0],
        files=build_files_of_buildable_designs,
    output:
        f"{RESULTS}/build/index.md",
    log:
        f"{RESULTS}/logs/build/index.log",
    conda:
        "../envs/gridshell.yaml"
    threads: 1
    resources:
        runtime=5,
        mem_mb=1000,
    script:
        "../scripts/build_index.py"

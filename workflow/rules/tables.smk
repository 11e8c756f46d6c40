rule tables:
    """Table 2 (best genes per design) and the summary next to the paper's values."""
    input:
        histories=expand(f"{RESULTS}/design/{{stem}}.nc", stem=stems()),
        references=expand(f"{RESULTS}/reference/{{stem}}.nc", stem=stems()),
        initials=sorted({f"{RESULTS}/initial/{r.target}_{r.rods}.nc" for r in RUNS}),
        table2=expand(
            f"{RESULTS}/reference/table2_{{target}}.nc",
            target=pipeline.table2_targets(config),
        ),
    output:
        table2_csv=report(
            f"{RESULTS}/tables/table2.csv",
            caption="../report/table2.rst",
            category="Tables",
        ),
        table2_md=f"{RESULTS}/tables/table2.md",
        summary_csv=report(
            f"{RESULTS}/tables/summary.csv",
            caption="../report/summary.rst",
            category="Tables",
        ),
        summary_md=f"{RESULTS}/tables/summary.md",
    log:
        f"{RESULTS}/logs/tables.log",
    conda:
        "../envs/gridshell.yaml"
    threads: 1
    resources:
        runtime=5,
        mem_mb=1000,
    script:
        "../scripts/tables.py"

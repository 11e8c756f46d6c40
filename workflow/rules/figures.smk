rule design_figures:
    """Figs. 10, 12-14 and 11 for one design."""
    input:
        history=rules.inverse_design.output.history,
        reference=rules.reference_simulation.output[0],
        initial=rules.initial_guess.output[0],
    output:
        **{
            f"{kind}_{ext}": report(
                f"{RESULTS}/figures/{{target}}_{{rods}}_{{optimizer}}_s{{seed}}/{kind}.{ext}",
                caption=f"../report/{kind}.rst",
                category="Designs",
                subcategory="{target}, {rods} rods, {optimizer}, seed {seed}",
                labels={"figure": kind, "format": ext},
            )
            for kind in FIGURE_KINDS
            for ext in ("png", "pdf")
        },
    log:
        f"{RESULTS}/logs/figures/{{target}}_{{rods}}_{{optimizer}}_s{{seed}}.log",
    conda:
        "../envs/gridshell.yaml"
    threads: 1
    resources:
        runtime=5,
        mem_mb=1000,
    script:
        "../scripts/design_figures.py"


rule rod_study_figure:
    """Fig. 15: footprints and shells of one target for every rod count."""
    input:
        rod_study_inputs,
    output:
        png=report(
            f"{RESULTS}/figures/rod_study_{{target}}.png",
            caption="../report/rod_study.rst",
            category="Studies",
        ),
        pdf=f"{RESULTS}/figures/rod_study_{{target}}.pdf",
    log:
        f"{RESULTS}/logs/figures/rod_study_{{target}}.log",
    conda:
        "../envs/gridshell.yaml"
    threads: 1
    resources:
        runtime=5,
        mem_mb=1000,
    script:
        "../scripts/rod_study_figure.py"


rule optimizer_figure:
    """Best fitness against simulations for every run."""
    input:
        expand(f"{RESULTS}/design/{{stem}}.nc", stem=stems()),
    output:
        png=report(
            f"{RESULTS}/figures/optimizers.png",
            caption="../report/optimizers.rst",
            category="Studies",
        ),
        pdf=f"{RESULTS}/figures/optimizers.pdf",
    log:
        f"{RESULTS}/logs/figures/optimizers.log",
    conda:
        "../envs/gridshell.yaml"
    threads: 1
    resources:
        runtime=5,
        mem_mb=1000,
    script:
        "../scripts/optimizer_figure.py"

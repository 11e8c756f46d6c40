# Solver studies: Fig. 9 (joint methods) and the speed-against-error Pareto fronts.


rule solver_study:
    """Fig. 9: explicit spring, implicit spring and shared node on the paper's scene."""
    output:
        dataset=f"{RESULTS}/studies/solvers/solvers.nc",
        png=report(
            f"{RESULTS}/studies/solvers/solvers.png",
            caption="../report/solver_study.rst",
            category="Studies",
        ),
        pdf=f"{RESULTS}/studies/solvers/solvers.pdf",
    log:
        f"{RESULTS}/logs/studies/solvers.log",
    benchmark:
        f"{RESULTS}/benchmarks/studies/solvers.tsv"
    conda:
        "../envs/gridshell.yaml"
    threads: 2
    resources:
        runtime=10,
        mem_mb=1500,
    params:
        mode=config["studies"]["solvers"],
    script:
        "../scripts/solver_study.py"


rule accuracy_study:
    """Speed against error of one forward solve on the Table 2 designs: Pareto fronts."""
    output:
        dataset=f"{RESULTS}/studies/accuracy/accuracy.nc",
        png=report(
            f"{RESULTS}/studies/accuracy/accuracy.png",
            caption="../report/accuracy_study.rst",
            category="Studies",
        ),
        pdf=f"{RESULTS}/studies/accuracy/accuracy.pdf",
    log:
        f"{RESULTS}/logs/studies/accuracy.log",
    benchmark:
        f"{RESULTS}/benchmarks/studies/accuracy.tsv"
    conda:
        "../envs/gridshell.yaml"
    threads: 1
    resources:
        runtime=5,
        mem_mb=750,
    params:
        mode=config["studies"]["accuracy"],
    script:
        "../scripts/accuracy_study.py"

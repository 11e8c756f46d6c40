"""Fig. 9 study (full grid or its quick subset) with the rule's threads as workers."""

from pathlib import Path

from gridshell import pipeline
from gridshell.reporting.joint_method_plots import write_solver_study
from gridshell.studies.joint_methods import SolverStudy, run_solver_study

# Workers are spawned processes that import this script again (see inverse_design.py).
if __name__ == "__main__":
    with pipeline.job_log(snakemake.log[0]) as log:
        workers = snakemake.threads
        settings = (
            SolverStudy.quick(workers)
            if snakemake.params.mode == "quick"
            else SolverStudy(workers=workers)
        )
        write_solver_study(run_solver_study(settings), Path(snakemake.output.dataset).parent)

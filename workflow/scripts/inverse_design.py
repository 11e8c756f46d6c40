"""Inverse design of one target × rod count × optimizer × seed (resumable)."""

from gridshell.optimize.run import design_summary, progress_line
from gridshell.pipeline import study

# Simulation workers are spawned processes, which import this script again: only the
# main process may run the job.
if __name__ == "__main__":
    with study.logged(snakemake.log[0]) as log:
        w = snakemake.wildcards
        run = study.Run(w.target, int(w.rods), w.optimizer, int(w.seed))
        outcome = study.design_run(
            snakemake.config,
            run,
            snakemake.output.history,
            snakemake.params.partial_dir,
            workers=snakemake.threads,
            progress=lambda report: print(progress_line(report), file=log, flush=True),
        )
        print("\n".join(design_summary(outcome)))

"""Inverse design of one target × rod count × optimizer × seed (resumable)."""

from gridshell import pipeline
from gridshell.optimize.outcome import design_summary, progress_line

# Simulation workers are spawned processes, which import this script again: only the
# main process may run the job.
if __name__ == "__main__":
    with pipeline.job_log(snakemake.log[0]) as log:
        w = snakemake.wildcards
        run = pipeline.Run(w.target, int(w.rods), w.optimizer, int(w.seed))
        outcome = pipeline.design_job(
            snakemake.config,
            run,
            snakemake.output.history,
            snakemake.params.partial_dir,
            workers=snakemake.threads,
            progress=lambda report: log.info(progress_line(report)),
            start_file=snakemake.input.get("start"),
        )
        log.info("\n".join(design_summary(outcome)))

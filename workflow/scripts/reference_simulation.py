"""Re-simulate the final design of one run at reference fidelity, with snapshots."""

from gridshell import pipeline
from gridshell.io import read_dataset, write_dataset
from gridshell.reporting.summary import result_summary

with pipeline.job_log(snakemake.log[0]) as log:
    w = snakemake.wildcards
    run = pipeline.Run(w.target, int(w.rods), w.optimizer, int(w.seed))
    ds = pipeline.reference_dataset(snakemake.config, run, read_dataset(snakemake.input.history))
    write_dataset(ds, snakemake.output[0])
    log.info(result_summary(ds))

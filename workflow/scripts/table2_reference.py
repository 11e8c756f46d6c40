"""Re-simulate the paper's Table 2 design of one paper target at reference fidelity."""

from gridshell import pipeline
from gridshell.io import write_dataset
from gridshell.reporting.summary import result_summary

with pipeline.job_log(snakemake.log[0]) as log:
    ds = pipeline.table2_dataset(snakemake.config, snakemake.wildcards.target)
    write_dataset(ds, snakemake.output[0])
    log.info(result_summary(ds))
    log.info(f"fitness check: {ds.attrs['fitness_check']}")

"""Best fitness against forward simulations for every optimizer run."""

from gridshell import pipeline
from gridshell.io import read_dataset
from gridshell.reporting import figures

with pipeline.job_log(snakemake.log[0]) as log:
    figures.optimizer_comparison(
        [read_dataset(p) for p in snakemake.input], [snakemake.output.png, snakemake.output.pdf]
    )

"""Fig. 15: one target designed with several rod counts."""

from gridshell import pipeline
from gridshell.io import read_dataset
from gridshell.reporting import figures, tables

with pipeline.job_log(snakemake.log[0]) as log:
    datasets = [read_dataset(p) for p in snakemake.input]
    reported = {tables.rod_count(ds): tables.printed_fitness(ds) for ds in datasets}
    figures.rod_study(datasets, [snakemake.output.png, snakemake.output.pdf], reported)

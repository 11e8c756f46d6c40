"""Best fitness against forward simulations for every optimizer run."""

from gridshell.io.datasets import read_dataset
from gridshell.pipeline import study
from gridshell.reporting import figures

with study.logged(snakemake.log[0]):
    figures.optimizer_comparison(
        [read_dataset(p) for p in snakemake.input], [snakemake.output.png, snakemake.output.pdf]
    )

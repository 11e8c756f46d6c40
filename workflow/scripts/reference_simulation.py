"""Re-simulate the final design of one run at reference fidelity, with snapshots."""

from gridshell.io.datasets import read_dataset, result_summary, write_dataset
from gridshell.pipeline import study

with study.logged(snakemake.log[0]):
    w = snakemake.wildcards
    run = study.Run(w.target, int(w.rods), w.optimizer, int(w.seed))
    ds = study.reference_dataset(snakemake.config, run, read_dataset(snakemake.input.history))
    write_dataset(ds, snakemake.output[0])
    print(result_summary(ds))

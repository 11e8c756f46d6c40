"""Simulate the area-based initial chromosome of one target and rod count."""

from gridshell.io.datasets import write_dataset
from gridshell.pipeline import study

with study.logged(snakemake.log[0]):
    w = snakemake.wildcards
    ds = study.initial_dataset(snakemake.config, w.target, int(w.rods))
    write_dataset(ds, snakemake.output[0])
    print(f"initial fitness (eq. 22): {float(ds.fitness):.4g}")

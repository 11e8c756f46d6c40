"""Simulate the area-based initial chromosome of one target and rod count."""

from gridshell import pipeline
from gridshell.io import write_dataset

with pipeline.job_log(snakemake.log[0]) as log:
    w = snakemake.wildcards
    ds = pipeline.initial_dataset(snakemake.config, w.target, int(w.rods))
    write_dataset(ds, snakemake.output[0])
    log.info(f"initial fitness (eq. 22): {float(ds.fitness):.4g}")

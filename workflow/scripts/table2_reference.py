"""Re-simulate the paper's Table 2 design of one paper target at reference fidelity."""

from gridshell.io.datasets import result_summary, write_dataset
from gridshell.pipeline import study

with study.logged(snakemake.log[0]):
    ds = study.table2_dataset(snakemake.config, snakemake.wildcards.target)
    write_dataset(ds, snakemake.output[0])
    print(result_summary(ds))
    print(f"fitness check: {ds.attrs['fitness_check']}")

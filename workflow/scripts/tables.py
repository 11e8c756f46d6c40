"""Table 2 (best genes) and the summary of every run."""

from gridshell import pipeline
from gridshell.io import read_dataset
from gridshell.reporting import tables

with pipeline.job_log(snakemake.log[0]) as log:
    inp, out = snakemake.input, snakemake.output
    references = [read_dataset(p) for p in inp.references]
    tables.write_table(tables.table2(references), out.table2_csv, out.table2_md, index=True)
    summary = tables.summary(
        [read_dataset(p) for p in inp.histories],
        references,
        [read_dataset(p) for p in inp.initials],
        [read_dataset(p) for p in inp.table2],
    )
    tables.write_summary(summary, out.summary_csv, out.summary_md)
    log.info(summary.to_string())

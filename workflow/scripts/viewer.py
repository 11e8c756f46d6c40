"""Interactive HTML viewer of one final design."""

from gridshell import pipeline
from gridshell.io import read_dataset
from gridshell.reporting.viewer import write_viewer

with pipeline.job_log(snakemake.log[0]) as log:
    source = snakemake.input[0]
    log.info(f"wrote {write_viewer(read_dataset(source), snakemake.output[0], source)}")

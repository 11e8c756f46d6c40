"""Cut list and exports of one final design."""

from pathlib import Path

from gridshell import build, pipeline
from gridshell.io import read_dataset

with pipeline.job_log(snakemake.log[0]) as log:
    source = snakemake.input[0]
    folder = Path(snakemake.output.files[0]).parent
    for path in build.write_design_files(read_dataset(source), source, folder):
        log.info(f"wrote {path}")

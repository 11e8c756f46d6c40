"""Index of the build files of every final design."""

import json
from pathlib import Path

from gridshell import build, pipeline

with pipeline.job_log(snakemake.log[0]) as log:
    statuses = json.loads(Path(snakemake.input.status).read_text())
    text = build.build_index(statuses)
    Path(snakemake.output[0]).write_text(text, encoding="utf-8")
    log.info(text)

"""Which final designs converged, so that they can be built from."""

from gridshell import build, pipeline
from gridshell.io import read_dataset

with pipeline.job_log(snakemake.log[0]) as log:
    statuses = [build.build_status(read_dataset(p), p) for p in snakemake.input]
    build.write_status(statuses, snakemake.output[0])
    for status in statuses:
        log.info(status["reason"] or f"{status['design']}: buildable")

"""Speed-against-error study (full or quick) on the Table 2 designs."""

from pathlib import Path

from gridshell import pipeline
from gridshell.reporting.accuracy_plots import write_accuracy_study
from gridshell.studies.accuracy import AccuracyStudy, run_accuracy_study

with pipeline.job_log(snakemake.log[0]) as log:
    settings = AccuracyStudy.quick() if snakemake.params.mode == "quick" else AccuracyStudy()
    write_accuracy_study(run_accuracy_study(settings), Path(snakemake.output.dataset).parent)

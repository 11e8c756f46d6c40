"""Speed-against-error study (full or quick) on the Table 2 designs."""

from pathlib import Path

from gridshell.pipeline import study
from gridshell.studies.accuracy import AccuracyStudy, run_accuracy_study, write_accuracy_study

with study.logged(snakemake.log[0]):
    settings = AccuracyStudy.quick() if snakemake.params.mode == "quick" else AccuracyStudy()
    write_accuracy_study(run_accuracy_study(settings), Path(snakemake.output.dataset).parent)

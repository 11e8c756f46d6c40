"""Per-design figures: fitness history, footprint, shell, rod profiles, buckling sequence."""

from gridshell import pipeline
from gridshell.io import read_dataset
from gridshell.reporting import figures

with pipeline.job_log(snakemake.log[0]) as log:
    out = snakemake.output
    reference = read_dataset(snakemake.input.reference)
    figures.fitness_history(
        read_dataset(snakemake.input.history),
        [out.fitness_png, out.fitness_pdf],
        read_dataset(snakemake.input.initial),
    )
    figures.footprint(reference, [out.footprint_png, out.footprint_pdf])
    figures.shell(reference, [out.shell_png, out.shell_pdf])
    figures.profiles(reference, [out.profiles_png, out.profiles_pdf])
    figures.snapshots(reference, [out.snapshots_png, out.snapshots_pdf])

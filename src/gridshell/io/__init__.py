"""Result datasets: xarray/netCDF with CF attributes and provenance, written atomically.

:mod:`.netcdf` holds the conventions every output follows, :mod:`.datasets` the dataset of one
forward simulation, :mod:`.files` all-or-nothing writing of a set of files."""

from gridshell.io.datasets import simulation_dataset
from gridshell.io.files import write_atomically
from gridshell.io.netcdf import (
    RESIDUAL_UNITS,
    cf_variable,
    fitness_units,
    gene_units,
    read_dataset,
    settings_json,
    to_json,
    write_dataset,
)

__all__ = [
    "RESIDUAL_UNITS",
    "cf_variable",
    "fitness_units",
    "gene_units",
    "read_dataset",
    "settings_json",
    "simulation_dataset",
    "to_json",
    "write_atomically",
    "write_dataset",
]

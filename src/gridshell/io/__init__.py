"""Result datasets: xarray/netCDF with CF attributes and provenance, written atomically."""

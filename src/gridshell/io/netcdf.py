"""Storage conventions shared by every output: CF ``units``/``long_name`` on variables, units of
genes and fitness, canonical JSON for structured attributes, atomic netCDF writes."""

from __future__ import annotations

import json
import os
import uuid
from dataclasses import asdict, is_dataclass
from pathlib import Path

import numpy as np
import xarray as xr

#: Units of the printed residual Gamma of each target kind (eqs. 1-4), see Target.residual.
RESIDUAL_UNITS = {
    "hemisphere": "m2",
    "paraboloid": "1",
    "semi-ellipsoid": "1",
    "gaussian": "m",
    "formula": "m",
}
#: Units of Gamma / R_eq (R_eq in m), i.e. of the eq. (22) fitness, per residual unit.
_PER_METRE = {"m2": "m", "m": "1", "1": "m-1"}


def cf_variable(dims, values, units: str, long_name: str, **attrs) -> xr.Variable:
    """An xarray variable with the CF ``units`` and ``long_name`` every output carries."""
    return xr.Variable(dims, values, attrs={"units": units, "long_name": long_name, **attrs})


def _json_safe(obj):
    """``obj`` with dataclasses/tuples/numpy values turned into JSON types (dicts, lists)."""
    if is_dataclass(obj) and not isinstance(obj, type):
        obj = asdict(obj)
    if isinstance(obj, dict):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def to_json(obj) -> str:
    """Canonical JSON text of ``obj`` (sorted keys), as stored in dataset attributes."""
    return json.dumps(_json_safe(obj), sort_keys=True)


def settings_json(settings) -> str:
    """Canonical JSON of simulation settings; its sha256 identifies the settings."""
    return to_json(settings.as_dict())


def gene_units(names) -> list[str]:
    """Unit of each gene: radii ``R_*`` in m, angles ``theta_*`` in rad."""
    return ["m" if name.startswith("R_") else "rad" for name in names]


def fitness_units(target_kind: str) -> str:
    """Units of eq. (22), mean |Gamma| / R_eq: Gamma as printed has kind-dependent units."""
    return _PER_METRE[RESIDUAL_UNITS[target_kind]]


def write_dataset(ds: xr.Dataset, path) -> Path:
    """Write ``ds`` to netCDF at ``path`` atomically (temporary file in the folder, then rename).

    A job killed while writing leaves the previous file (or none), never a truncated one.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    try:
        ds.to_netcdf(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def read_dataset(path) -> xr.Dataset:
    """Read a dataset fully into memory and close the file (safe to overwrite afterwards)."""
    with xr.open_dataset(path, decode_timedelta=False) as ds:
        return ds.load()

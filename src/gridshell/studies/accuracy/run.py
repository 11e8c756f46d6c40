"""Run the whole accuracy study: warm-up, the sweeps on every target, the cost study, and
the dataset with its fronts and choices."""

from __future__ import annotations

import os
import time

import numpy as np
import xarray as xr

from gridshell.studies.accuracy.dataset import study_dataset
from gridshell.studies.accuracy.measure import measure_scaling, measure_target, warm_up
from gridshell.studies.accuracy.plan import AccuracyStudy, planned_settings


def run_accuracy_study(study: AccuracyStudy | None = None) -> xr.Dataset:
    """Run the sweeps on every target and the cost study; the dataset of
    :func:`~gridshell.studies.accuracy.dataset.study_dataset`. Raises RuntimeError if a
    reference does not converge."""
    study = study or AccuracyStudy()
    start, load_start = time.perf_counter(), _load()
    plan = planned_settings(study)
    warm_up([s for s, _ in plan])
    per_target = {name: measure_target(study, name, plan) for name in study.targets}
    scaling = measure_scaling(study)
    return study_dataset(
        study, plan, per_target, scaling, time.perf_counter() - start, (load_start, _load())
    )


def _load() -> float:
    """1-minute load average of the machine (NaN where unknown): other jobs slow the timings."""
    try:
        return float(os.getloadavg()[0])
    except OSError:
        return np.nan

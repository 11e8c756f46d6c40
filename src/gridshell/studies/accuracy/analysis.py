"""What the accuracy study's runs say: power-law cost fits, Pareto fronts, the chosen default
and the tables of runs, fronts and choices.

The default is chosen from the data (:func:`choose_default`): the cheapest setting whose max
node distance and relative fitness error are at most the study's thresholds on every target the
optimiser can rank, i.e. whose reference design is admissible (strain within the optimiser's
strain limit, stable, above ground); designs beyond the strain limit get an infinite fitness
whatever their accuracy. Only ok runs enter the Pareto fronts and the choice.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import xarray as xr

from gridshell.io import cf_variable
from gridshell.studies.accuracy.measure import BOOLEAN_FLAGS, OK, STATUSES


def fit_power_law(x, y) -> tuple[float, float]:
    """Least squares on logs, ``y = c x^p``: returns (p, c); NaN for fewer than two usable
    (finite, positive) points or a single x."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    use = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    if use.sum() < 2 or np.ptp(x[use]) == 0:
        return np.nan, np.nan
    p, log_c = np.polyfit(np.log(x[use]), np.log(y[use]), 1)
    return float(p), float(np.exp(log_c))


def pareto_front(cost, error, valid=None, resolution: float = 0.0) -> np.ndarray:
    """Mask of the non-dominated points minimising both ``cost`` and ``error``.

    Point i is dominated when another valid point j is strictly cheaper with an error at most
    ``(1 + resolution)`` times that of i, or as cheap with a strictly smaller error. With
    ``resolution = 0`` this is Pareto dominance; a positive ``resolution`` also drops points
    that buy a negligible gain in error (e.g. 1e-10 relative, from a tighter force tolerance)
    with more time, so the front is a subset of the exact one. Points that are not ``valid`` or
    not finite are never on the front and dominate nothing."""
    cost, error = np.asarray(cost, dtype=float), np.asarray(error, dtype=float)
    ok = np.isfinite(cost) & np.isfinite(error)
    if valid is not None:
        ok &= np.asarray(valid, dtype=bool)
    front = ok.copy()
    for i in np.flatnonzero(ok):
        cheaper = (cost < cost[i]) & (error <= (1.0 + resolution) * error[i])
        better = (cost <= cost[i]) & (error < error[i])
        front[i] = not np.any(ok & (cheaper | better))
    return front


#: The relative fitness error variable of each fitness measure (node mean, station mean).
FITNESS_ERRORS = {"node": "fitness_rel_error", "station": "station_fitness_rel_error"}


def _eligible(
    ds: xr.Dataset, max_distance: float, fitness_rtol: float, measure: str = "node"
) -> xr.DataArray:
    """(target, run): ok, within both thresholds (NaN compares False)."""
    return (
        (ds.status == OK)
        & (ds.max_distance <= max_distance)
        & (ds[FITNESS_ERRORS[measure]] <= fitness_rtol)
    )


def choose_default(
    ds: xr.Dataset,
    max_distance: float | None = None,
    fitness_rtol: float | None = None,
    targets=None,
    measure: str = "node",
) -> int | None:
    """Index along ``run`` of the cheapest setting that is ok with max node distance at most
    ``max_distance`` (m) and relative fitness error at most ``fitness_rtol`` on every target of
    ``targets`` (default: the targets the optimiser can rank, ``rankable``; all if none is);
    cost: the sum of the median wall times over those targets. None if no setting qualifies.
    Thresholds default to the study's (dataset attributes); ``measure`` names the fitness
    whose error counts (``"node"``, the paper's mean, or ``"station"``)."""
    if measure not in FITNESS_ERRORS:
        raise ValueError(
            f"unknown fitness measure {measure!r}; expected one of {list(FITNESS_ERRORS)}"
        )
    max_distance = float(ds.attrs["max_distance_m"] if max_distance is None else max_distance)
    fitness_rtol = float(ds.attrs["fitness_rtol"] if fitness_rtol is None else fitness_rtol)
    if targets is None:
        rankable = [str(t) for t, r in zip(ds.target.values, ds.rankable.values, strict=True) if r]
        targets = rankable or [str(t) for t in ds.target.values]
    sub = ds.sel(target=list(targets))
    good = _eligible(sub, max_distance, fitness_rtol, measure).all("target").values
    if not good.any():
        return None
    cost = sub.wall_time.sum("target").values
    candidates = np.flatnonzero(good)
    return int(candidates[np.argmin(cost[candidates])])


def annotate(ds: xr.Dataset) -> xr.Dataset:
    """(Re)compute the Pareto fronts and the chosen defaults from the dataset's values and its
    thresholds (attributes): ``on_front`` (time vs max node distance), ``on_front_fitness``
    (time vs relative fitness error), ``chosen_run_per_target`` and ``chosen_run`` (-1: none)."""
    ok = (ds.status == OK).values
    resolution = float(ds.attrs.get("front_resolution", 0.0))
    fronts = {
        key: np.stack(
            [
                pareto_front(ds.wall_time.values[i], ds[var].values[i], ok[i], resolution)
                for i in range(ds.sizes["target"])
            ]
        ).astype(np.int8)
        for key, var in (("d", "max_distance"), ("f", "fitness_rel_error"))
    }
    per_target = [choose_default(ds, targets=[t]) for t in ds.target.values]
    overall = choose_default(ds)
    ds = ds.assign(
        on_front=cf_variable(
            ("target", "run"),
            fronts["d"],
            "1",
            "on the Pareto front of wall time vs max node distance (ok runs, errors "
            "within front_resolution count as equal)",
            **BOOLEAN_FLAGS,
        ),
        on_front_fitness=cf_variable(
            ("target", "run"),
            fronts["f"],
            "1",
            "on the Pareto front of wall time vs relative fitness error (ok runs)",
            **BOOLEAN_FLAGS,
        ),
        chosen_run_per_target=cf_variable(
            "target",
            [-1 if c is None else c for c in per_target],
            "1",
            "cheapest run within both thresholds on this target (-1: none)",
        ),
        chosen_run=cf_variable(
            (),
            -1 if overall is None else overall,
            "1",
            "cheapest run within both thresholds on every rankable target (-1: none)",
        ),
        default_run=cf_variable((), _default_index(ds), "1", "run of the current library default"),
    )
    ds.attrs["chosen_default"] = "none" if overall is None else str(ds.label.values[overall])
    return ds


def _default_index(ds: xr.Dataset) -> int:
    """Run of the current library default (knob ``default``); -1 if the study has none."""
    hits = np.flatnonzero(ds.knob.values == "default")
    return int(hits[0]) if len(hits) else -1


def run_table(ds: xr.Dataset, target: str) -> pd.DataFrame:
    """Every run of one target: setting, status, times, errors, front and choice flags."""
    t = ds.sel(target=target)
    chosen = int(t.chosen_run_per_target)
    return pd.DataFrame(
        {
            "target": target,
            "setting": t.label.values,
            "knob": t.knob.values,
            "status": [STATUSES[int(s)] for s in t.status.values],
            "wall [ms]": 1e3 * t.wall_time.values,
            "CPU [ms]": 1e3 * t.cpu_time.values,
            "free DOFs": t.free_dofs.values,
            "max dist [mm]": 1e3 * t.max_distance.values,
            "RMS dist [mm]": 1e3 * t.rms_distance.values,
            "fitness err [%]": 1e2 * t.fitness_rel_error.values,
            "station fitness err [%]": 1e2 * t.station_fitness_rel_error.values,
            "front": t.on_front.values.astype(bool),
            "chosen (target)": ds.run.values == chosen,
            "chosen (all)": ds.run.values == int(ds.chosen_run),
            "default": ds.run.values == int(ds.default_run),
        }
    )


def pareto_table(ds: xr.Dataset) -> pd.DataFrame:
    """Per target, the points on the front of wall time vs max node distance plus the current
    default and the chosen settings, cheapest first. Failed runs never appear."""
    parts = []
    for target in ds.target.values:
        table = run_table(ds, str(target))
        keep = table.front | table["chosen (target)"] | table["chosen (all)"] | table.default
        parts.append(table[keep & (table.status != "failed")].sort_values("wall [ms]"))
    return pd.concat(parts, ignore_index=True)


def chosen_table(ds: xr.Dataset) -> pd.DataFrame:
    """Per target: the current default, the cheapest setting within the thresholds on that
    target and the overall choice, with measured time and errors."""
    rows = []
    for target in ds.target.values:
        table = run_table(ds, str(target))
        picks = [
            ("default", int(ds.default_run)),
            ("chosen for this target", int(ds.chosen_run_per_target.sel(target=target))),
            ("chosen for all rankable targets", int(ds.chosen_run)),
        ]
        for what, run in picks:
            row = {
                "target": str(target),
                "which": what,
                "rankable": bool(ds.rankable.sel(target=target)),
            }
            if run < 0:
                row["setting"] = "none within the thresholds"
            else:
                row |= (
                    table.iloc[run]
                    .drop(["target", "front", "chosen (target)", "chosen (all)", "default"])
                    .to_dict()
                )
            rows.append(row)
    return pd.DataFrame(rows)

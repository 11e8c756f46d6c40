"""The accuracy study's netCDF dataset: every run over (target, run), the references per
target and the cost study over rods, with CF units and long names.

Errors of a run: the max and RMS node distance (m) to the reference (see
:mod:`~gridshell.studies.accuracy.measure`) and the fitness error |fitness - fitness_ref| of
eq. (22), absolute and relative to fitness_ref, for the paper's node mean and for the station
mean (:mod:`gridshell.mechanics.stations`, the same stations at every resolution). The cost
study fits power laws of time against free DOFs and against rods. Pareto fronts and choices
are added by :func:`~gridshell.studies.accuracy.analysis.annotate`.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, fields
from datetime import UTC, datetime

import numpy as np
import xarray as xr

import gridshell
from gridshell.io import cf_variable, fitness_units, to_json
from gridshell.studies.accuracy.analysis import annotate, fit_power_law
from gridshell.studies.accuracy.measure import (
    BOOLEAN_FLAGS,
    FAILED,
    STATUS_FLAGS,
    Measured,
    TargetRuns,
    shape_errors,
    status_of,
    unknowns,
)
from gridshell.studies.accuracy.plan import DEFAULT_SETTING, AccuracyStudy, Setting
from gridshell.surfaces.targets import paper_target


def study_dataset(
    study: AccuracyStudy,
    plan,
    per_target: dict[str, TargetRuns],
    scaling: list[Measured],
    total_wall_time: float,
    load=(np.nan, np.nan),
) -> xr.Dataset:
    """Dataset over (target, run) and rods: times, errors, status, fronts, choices, cost fit.
    ``plan``: the (setting, knob) pairs of
    :func:`~gridshell.studies.accuracy.plan.planned_settings`; ``per_target``: the runs of each
    target in plan order; ``load``: 1-minute load average at start and end."""
    names = list(per_target)
    shape = (len(names), len(plan))
    num = {
        k: np.full(shape, np.nan) for k in ("wall", "cpu", "dmax", "drms", "fit", "sfit", "strain")
    }
    ints = {
        k: np.zeros(shape, dtype=np.int64)
        for k in ("dofs", "free", "unknowns", "iterations", "steps")
    }
    status, gc7 = np.full(shape, FAILED, dtype=np.int8), np.zeros(shape, dtype=np.int8)
    reason = np.full(shape, "", dtype=object)
    ref_rows = []
    for i, name in enumerate(names):
        data = per_target[name]
        ref = data.reference.result
        for j, m in enumerate(data.runs):
            r = m.result
            status[i, j] = status_of(r)
            num["wall"][i, j], num["cpu"][i, j] = m.wall_time, m.cpu_time
            num["dmax"][i, j], num["drms"][i, j] = shape_errors(r, ref, data.group)
            if status[i, j] != FAILED:
                num["fit"][i, j], num["sfit"][i, j] = r.fit.fitness, r.fit.station_fitness
            num["strain"][i, j] = r.max_strain
            ints["dofs"][i, j], ints["free"][i, j] = r.n_dofs, r.n_free
            ints["unknowns"][i, j] = unknowns(r)
            ints["iterations"][i, j], ints["steps"][i, j] = r.iterations, r.steps
            gc7[i, j], reason[i, j] = int(r.gc7_ok), r.reason
        check = data.check
        ref_rows.append(
            dict(
                fitness=ref.fit.fitness,
                station_fitness=ref.fit.station_fitness,
                wall=data.reference.wall_time,
                dofs=ref.n_dofs,
                free=ref.n_free,
                strain=ref.max_strain,
                stable=int(ref.stability.stable),
                gc7=int(ref.gc7_ok),
                units=fitness_units(paper_target(name).kind),
                check_distance=shape_errors(check, ref, data.group)[0],
                check_fitness=_rel(check.fit.fitness, ref.fit.fitness, status_of(check)),
                check_station_fitness=_rel(
                    check.fit.station_fitness, ref.fit.station_fitness, status_of(check)
                ),
            )
        )
    ref_fit = np.array([r["fitness"] for r in ref_rows])
    fit_err = np.abs(num["fit"] - ref_fit[:, None])
    ref_sfit = np.array([r["station_fitness"] for r in ref_rows])
    sfit_err = np.abs(num["sfit"] - ref_sfit[:, None])
    rankable = np.array(
        [r["strain"] <= study.strain_limit and r["stable"] and r["gc7"] for r in ref_rows],
        dtype=np.int8,
    )
    tr = ("target", "run")
    data_vars = {
        "status": cf_variable(
            tr,
            status,
            "1",
            "outcome of the run",
            **STATUS_FLAGS,
        ),
        "reason": cf_variable(tr, reason.astype(str), "1", "solver status message"),
        "wall_time": cf_variable(
            tr,
            num["wall"],
            "s",
            "median wall-clock time of one forward solve "
            "(network construction included; to failure for failed runs)",
        ),
        "cpu_time": cf_variable(tr, num["cpu"], "s", "median CPU time of one forward solve"),
        "max_distance": cf_variable(
            tr,
            num["dmax"],
            "m",
            "largest node distance to the reference at "
            "equal rest arc length, nearest mirror image (NaN: failed run)",
        ),
        "rms_distance": cf_variable(
            tr,
            num["drms"],
            "m",
            "RMS node distance to the reference at "
            "equal rest arc length, nearest mirror image (NaN: failed run)",
        ),
        "fitness": cf_variable(
            tr,
            num["fit"],
            "mixed: per target, see fitness_units",
            "fitness of eq. (22), R_eq as in the text (NaN: failed run)",
        ),
        "fitness_error": cf_variable(
            tr,
            fit_err,
            "mixed: per target, see fitness_units",
            "|fitness - reference fitness| (NaN: failed run)",
        ),
        "fitness_rel_error": cf_variable(
            tr, fit_err / ref_fit[:, None], "1", "|fitness - reference fitness| / reference fitness"
        ),
        "station_fitness": cf_variable(
            tr,
            num["sfit"],
            "mixed: per target, see fitness_units",
            "fitness of eq. (22) on stations fixed in rest arc length (NaN: failed run)",
        ),
        "station_fitness_error": cf_variable(
            tr,
            sfit_err,
            "mixed: per target, see fitness_units",
            "|station fitness - reference station fitness| (NaN: failed run)",
        ),
        "station_fitness_rel_error": cf_variable(
            tr,
            sfit_err / ref_sfit[:, None],
            "1",
            "|station fitness - reference station fitness| / reference station fitness",
        ),
        "max_strain": cf_variable(tr, num["strain"], "1", "largest absolute axial strain"),
        "gc7_ok": cf_variable(
            tr,
            gc7,
            "1",
            "all nodes above ground (GC7)",
            **BOOLEAN_FLAGS,
        ),
        "dofs": cf_variable(tr, ints["dofs"], "1", "degrees of freedom of the model"),
        "free_dofs": cf_variable(tr, ints["free"], "1", "free (unprescribed) degrees of freedom"),
        "unknowns": cf_variable(
            tr, ints["unknowns"], "1", "unknowns of the Newton system (after symmetry reduction)"
        ),
        "iterations": cf_variable(tr, ints["iterations"], "1", "Newton iterations in all"),
        "steps": cf_variable(tr, ints["steps"], "1", "continuation or time steps"),
        "reference_fitness": cf_variable(
            "target",
            ref_fit,
            "mixed: per target, see fitness_units",
            "fitness of eq. (22) of the reference",
        ),
        "reference_station_fitness": cf_variable(
            "target",
            ref_sfit,
            "mixed: per target, see fitness_units",
            "fitness of eq. (22) on stations of the reference",
        ),
        "fitness_units": cf_variable(
            "target",
            [r["units"] for r in ref_rows],
            "1",
            "units of the fitness of eq. (22) for the target",
        ),
        "reference_wall_time": cf_variable(
            "target", [r["wall"] for r in ref_rows], "s", "wall-clock time of the reference solve"
        ),
        "reference_free_dofs": cf_variable(
            "target", [r["free"] for r in ref_rows], "1", "free degrees of freedom of the reference"
        ),
        "reference_max_strain": cf_variable(
            "target",
            [r["strain"] for r in ref_rows],
            "1",
            "largest absolute axial strain of the reference",
        ),
        "reference_check_distance": cf_variable(
            "target",
            [r["check_distance"] for r in ref_rows],
            "m",
            "largest node distance between the reference and its check solve (at "
            "check_nodes_per_cell): an estimate of the reference's own error",
        ),
        "reference_check_fitness_rel": cf_variable(
            "target",
            [r["check_fitness"] for r in ref_rows],
            "1",
            "relative fitness difference between the reference and its check solve",
        ),
        "reference_check_station_fitness_rel": cf_variable(
            "target",
            [r["check_station_fitness"] for r in ref_rows],
            "1",
            "relative station fitness difference between the reference and its check solve",
        ),
        "rankable": cf_variable(
            "target",
            rankable,
            "1",
            "reference design admissible to the "
            "optimiser (strain <= strain_limit, stable, GC7): its accuracy "
            "matters for ranking",
            **BOOLEAN_FLAGS,
        ),
    }
    coords = _run_coords(plan) | {"target": cf_variable("target", names, "1", "Table 2 design")}
    ds = xr.Dataset(data_vars, coords=coords)
    ds = ds.assign(_scaling_vars(study, scaling))
    ds.attrs = _attrs(study, total_wall_time, load)
    return annotate(ds)


def _rel(value: float, reference: float, status: int) -> float:
    """|value - reference| / reference, NaN for a failed run."""
    return abs(value - reference) / reference if status != FAILED else np.nan


def _run_coords(plan) -> dict:
    """Coordinates along ``run``: index, knob, label and every field of the setting."""
    settings = [s for s, _ in plan]
    coords = {
        "run": cf_variable("run", np.arange(len(plan)), "1", "setting index"),
        "knob": cf_variable(
            "run", [k for _, k in plan], "1", "sweep the setting belongs to (first one if several)"
        ),
        "label": cf_variable("run", [s.label for s in settings], "1", "setting in words"),
    }
    units = {
        "nodes_per_cell": ("1", "edges per grid cell"),
        "force_rtol": ("1", "Newton force tolerance relative to EI / L^2"),
        "first_step": ("1", "first continuation step in the actuation parameter"),
        "growth": ("1", "continuation step growth factor"),
        "dt": ("s", "dynamic time step"),
        "solver": ("1", "solver"),
        "model": ("1", "rod model"),
        "joint": ("1", "joint method at the crossings"),
    }
    for f in fields(Setting):
        unit, long_name = units[f.name]
        coords[f.name] = cf_variable("run", [getattr(s, f.name) for s in settings], unit, long_name)
    return coords


def _scaling_vars(study: AccuracyStudy, scaling: list[Measured]) -> dict:
    """Variables over ``rods``: times, DOFs, status of the cost study and its power-law fits
    (converged runs only)."""
    n = list(study.rods_per_direction)
    rods = [2 * k for k in n]
    wall = np.array([m.wall_time for m in scaling])
    cpu = np.array([m.cpu_time for m in scaling])
    free = np.array([m.result.n_free for m in scaling])
    ok = np.array([status_of(m.result) != FAILED for m in scaling])
    p_dofs, c_dofs = fit_power_law(free[ok], wall[ok])
    p_rods, c_rods = fit_power_law(np.array(rods)[ok], wall[ok])
    p_cpu, _ = fit_power_law(free[ok], cpu[ok])
    return {
        "scaling_wall_time": cf_variable(
            "rods", wall, "s", "median wall-clock time of one forward solve, default static setting"
        ),
        "scaling_cpu_time": cf_variable("rods", cpu, "s", "median CPU time of one forward solve"),
        "scaling_dofs": cf_variable(
            "rods", [m.result.n_dofs for m in scaling], "1", "degrees of freedom of the model"
        ),
        "scaling_free_dofs": cf_variable("rods", free, "1", "free degrees of freedom"),
        "scaling_unknowns": cf_variable(
            "rods",
            [unknowns(m.result) for m in scaling],
            "1",
            "unknowns of the Newton system (after symmetry reduction)",
        ),
        "scaling_status": cf_variable(
            "rods",
            [status_of(m.result) for m in scaling],
            "1",
            "outcome of the run",
            **STATUS_FLAGS,
        ),
        "scaling_reason": cf_variable(
            "rods", [m.result.reason for m in scaling], "1", "solver status message"
        ),
        "scaling_fitness": cf_variable(
            "rods",
            [m.result.fit.fitness for m in scaling],
            fitness_units(paper_target(study.scaling_target).kind),
            "fitness of eq. (22)",
        ),
        "exponent_time_vs_dofs": cf_variable(
            (),
            p_dofs,
            "1",
            "p in wall time = c * free_dofs^p (least squares on logs, converged runs)",
        ),
        "prefactor_time_vs_dofs": cf_variable((), c_dofs, "s", "c in wall time = c * free_dofs^p"),
        "exponent_time_vs_rods": cf_variable((), p_rods, "1", "p in wall time = c * rods^p"),
        "prefactor_time_vs_rods": cf_variable((), c_rods, "s", "c in wall time = c * rods^p"),
        "exponent_cpu_time_vs_dofs": cf_variable((), p_cpu, "1", "p in CPU time = c * free_dofs^p"),
        "rods": cf_variable("rods", rods, "1", "total rod count (both directions)"),
        "rods_per_direction": cf_variable("rods", n, "1", "rods per direction"),
    }


def _attrs(study: AccuracyStudy, total_wall_time: float, load) -> dict:
    """Global attributes: provenance, the study, its thresholds and why, how it was timed."""
    return {
        "Conventions": "CF-1.8",
        "title": "gridshell accuracy study: wall time against shape and fitness error of one "
        "forward solve, Table 2 designs",
        "history": f"{datetime.now(UTC).isoformat(timespec='seconds')} gridshell study accuracy",
        "source": f"gridshell {gridshell.__version__}",
        "study": to_json(asdict(study)),
        "default_setting": DEFAULT_SETTING.label,
        "reference_setting": study.reference.label,
        "max_distance_m": study.max_distance,
        "fitness_rtol": study.fitness_rtol,
        "strain_limit": study.strain_limit,
        "front_resolution": study.front_resolution,
        "threshold_reason": (
            f"max node distance <= {study.max_distance * 1e3:g} mm: a fabrication tolerance, "
            "well below the 2-13 mm node-to-target distances of good designs. Relative fitness "
            f"error <= {study.fitness_rtol:g}: well below the differences (10 % and more) "
            "between the designs the optimiser ranks; the fitness error is mostly the sampling "
            "bias of the node mean in eq. (22), which differs from design to design, so it does "
            "not cancel when designs are compared. Both on every rankable target (reference "
            f"strain <= {study.strain_limit:g}, stable, GC7): a design beyond the strain limit "
            "gets an infinite fitness whatever the solve's accuracy."
        ),
        "timing": "median of repeated simulate() calls after a numba warm-up, one process, "
        "time.perf_counter (wall) and time.process_time (CPU)",
        "total_wall_time_s": float(total_wall_time),
        "load_average_1min_start_end": json.dumps([float(x) for x in load]),
        "cpu_count": os.cpu_count() or 0,
    }

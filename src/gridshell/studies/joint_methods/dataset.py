"""The joint-method study's dataset over (method, k_s, dt, discretisation) and its table."""

from __future__ import annotations

import json
from dataclasses import asdict
from datetime import UTC, datetime

import numpy as np
import pandas as pd
import xarray as xr

import gridshell
from gridshell.io import cf_variable, to_json
from gridshell.mechanics.section import Section
from gridshell.studies.joint_methods.measure import FAILED, OUTCOMES, Measured, classify
from gridshell.studies.joint_methods.scene import (
    BOUNDARY_RADIUS,
    FOOTPRINT_RADIUS,
    PAPER,
    RODS_PER_DIRECTION,
    Run,
    SolverStudy,
)


def grid_index(study: SolverStudy, run: Run) -> list[tuple[int, int, int, int]]:
    """Cells of the (method, k_s, dt, discretisation) grid a run fills."""
    m = study.methods.index(run.method)
    t = study.time_steps.index(run.dt)
    d = [name for name, _ in study.discretisations].index(run.discretisation)
    ks = (
        range(len(study.spring_stiffness))
        if run.method == "shared"
        else [study.spring_stiffness.index(run.k_s)]
    )
    return [(m, k, t, d) for k in ks]


def study_dataset(
    study: SolverStudy,
    runs: list[Run],
    measured: list[Measured],
    references: dict[str, Measured],
    total_wall_time: float,
) -> xr.Dataset:
    """Dataset over (method, k_s, dt, discretisation): outcome, wall and CPU time, distance,
    DOFs."""
    shape = (
        len(study.methods),
        len(study.spring_stiffness),
        len(study.time_steps),
        len(study.discretisations),
    )
    outcome = np.full(shape, FAILED, dtype=np.int8)
    wall, cpu, distance, gap = (np.full(shape, np.nan) for _ in range(4))
    dofs, steps = np.zeros(shape, dtype=np.int64), np.zeros(shape, dtype=np.int64)
    reason = np.full(shape, "", dtype=object)
    for run, m in zip(runs, measured, strict=True):
        result = m.result
        code, dist = classify(result, references[run.discretisation].result, study.tolerance)
        for cell in grid_index(study, run):
            outcome[cell], distance[cell], wall[cell] = code, dist, result.wall_time
            cpu[cell] = m.cpu_time
            gap[cell], dofs[cell], steps[cell] = result.joint_gap, result.n_dofs, result.steps
            reason[cell] = result.reason
    names = [name for name, _ in study.discretisations]
    ref = [references[name] for name in names]
    grid = ("method", "k_s", "dt", "discretisation")
    per_run = {  # name: (values, units, long name) over the grid
        "wall_time": (wall, "s", "wall-clock time of the run (to failure for failed runs)"),
        "cpu_time": (cpu, "s", "CPU time of the run's process (to failure for failed runs)"),
        "max_distance": (
            distance,
            "m",
            "largest node distance to the reference or its nearest mirror image (NaN: failed run)",
        ),
        "joint_gap": (gap, "m", "largest distance between spring-joined nodes at the end"),
        "dofs": (dofs, "1", "degrees of freedom of the model"),
        "steps": (steps, "1", "time and relaxation steps taken"),
        "reason": (reason.astype(str), "1", "solver status message"),
    }
    data = {
        "outcome": cf_variable(
            grid,
            outcome,
            "1",
            "outcome of the run against the shared-node reference",
            flag_values=np.arange(3, dtype=np.int8),
            flag_meanings=" ".join(OUTCOMES),
        ),
    }
    data |= {name: cf_variable(grid, *spec) for name, spec in per_run.items()}
    data |= {
        "reference_wall_time": cf_variable(
            "discretisation",
            [r.result.wall_time for r in ref],
            "s",
            "wall-clock time of the reference run",
        ),
        "reference_cpu_time": cf_variable(
            "discretisation", [r.cpu_time for r in ref], "s", "CPU time of the reference run"
        ),
        "reference_dofs": cf_variable(
            "discretisation",
            [r.result.n_dofs for r in ref],
            "1",
            "degrees of freedom of the reference run",
        ),
        "total_wall_time": cf_variable(
            (), total_wall_time, "s", "wall-clock time of the whole study, references included"
        ),
        "total_cpu_time": cf_variable(
            (),
            sum(m.cpu_time for m in [*measured, *references.values()]),
            "s",
            "CPU time of all runs, references included",
        ),
    }
    coords = {
        "method": cf_variable("method", list(study.methods), "1", "joint method at the crossings"),
        "k_s": cf_variable(
            "k_s",
            list(study.spring_stiffness),
            "1",
            "spring constant k_s / EI (k_s = c EI / (1 m)^2 in N, stiffness k_s / 1e-6 m)",
        ),
        "dt": cf_variable("dt", list(study.time_steps), "s", "fixed time step"),
        "discretisation": cf_variable("discretisation", names, "1", "discretisation name"),
        "nodes_per_cell": cf_variable(
            "discretisation", [k for _, k in study.discretisations], "1", "edges per grid cell"
        ),
    }
    return xr.Dataset(data, coords=coords, attrs=_attrs(study))


def _attrs(study: SolverStudy) -> dict:
    return {
        "Conventions": "CF-1.8",
        "title": "gridshell solver study (paper Fig. 9): joint methods, spring stiffness, "
        "time step",
        "history": f"{datetime.now(UTC).isoformat(timespec='seconds')} gridshell study solvers",
        "source": f"gridshell {gridshell.__version__}: dynamic solver, centreline model",
        "scene": to_json(
            {
                "footprint_radius_m": FOOTPRINT_RADIUS,
                "boundary_radius_m": BOUNDARY_RADIUS,
                "rods": 2 * RODS_PER_DIRECTION,
                "section": Section().as_dict(),
                "boundary_speed_m_per_s": study.boundary_speed,
                "actuation_time_s": study.actuation_time,
                "total_time_s": study.total_time,
            }
        ),
        "study": to_json(asdict(study)),
        "EI": float(min(Section().EI)),
        "EI_units": "N m2",
        "tolerance_m": study.tolerance,
        "classification": "correct: converged and max node distance <= tolerance to the "
        "shared-node reference (largest dt, step halving allowed, 100x "
        "tighter force tolerance) or one of its mirror images; wrong: "
        "converged farther; failed: no convergence, blow-up or NaN",
        "shared_method": "no spring: one run per (dt, discretisation), repeated along k_s",
        "paper_reported": json.dumps(PAPER["reported"], sort_keys=True),
    }


def study_table(ds: xr.Dataset) -> pd.DataFrame:
    """One row per run: method, k_s / EI, dt, discretisation, DOFs, outcome, time, distance."""
    rows = []
    for method in ds.method.values:
        stiffness = ds.k_s.values if method != "shared" else ds.k_s.values[:1]
        for k_s in stiffness:
            for dt in ds.dt.values:
                for disc in ds.discretisation.values:
                    cell = ds.sel({"method": method, "k_s": k_s, "dt": dt, "discretisation": disc})
                    rows.append(
                        {
                            "method": method,
                            "k_s/EI": "-" if method == "shared" else f"{k_s:g}",
                            "dt [s]": f"{dt:g}",
                            "discretisation": str(disc),
                            "dofs": int(cell.dofs),
                            "outcome": OUTCOMES[int(cell.outcome)],
                            "wall time [s]": float(cell.wall_time),
                            "CPU time [s]": float(cell.cpu_time),
                            "max dist [mm]": 1e3 * float(cell.max_distance),
                            "joint gap [mm]": 1e3 * float(cell.joint_gap),
                        }
                    )
    return pd.DataFrame(rows)

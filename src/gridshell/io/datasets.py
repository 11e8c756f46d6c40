"""The result dataset of a forward simulation: one schema, CF attributes, atomic netCDF files.

:func:`simulation_dataset` turns a :class:`~gridshell.simulation.simulate.SimulationResult` into an
``xarray.Dataset`` in SI units. Every variable and coordinate carries ``units`` and
``long_name``; flags are 0/1 integers and structured metadata (target parameters, settings,
merged ends) are JSON strings, because netCDF attributes cannot hold bools, None or dicts.
Variables that would be undefined (shape errors without a target, the smallest eigenvalue when
not computed, snapshots when none were asked for) are omitted rather than filled with NaN.
"""

from __future__ import annotations

import hashlib
import json
import os
import uuid
from dataclasses import asdict, is_dataclass
from datetime import UTC, datetime
from pathlib import Path

import numba
import numpy as np
import scipy
import xarray as xr

import gridshell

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


def _flag(dims, values, long_name: str) -> xr.Variable:
    """A 0/1 integer flag (netCDF has no bool)."""
    return cf_variable(
        dims,
        np.asarray(values, dtype=np.int8),
        "1",
        long_name,
        flag_values=np.array([0, 1], dtype=np.int8),
        flag_meanings="false true",
    )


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


def _coords(result, design, settings) -> dict:
    coords = {
        "xyz": cf_variable("xyz", ["x", "y", "z"], "1", "Cartesian component"),
        "gene": cf_variable("gene", list(design.gene_names), "1", "gene name (chromosome order)"),
    }
    if result.snapshots:
        static = settings.solver == "static"
        coords["snapshot_parameter"] = cf_variable(
            "snapshot",
            [float(s) for s, _ in result.snapshots],
            "1" if static else "s",
            "actuation parameter lambda of the static continuation"
            if static
            else "time of the dynamic simulation",
        )
    return coords


def _geometry(result, design) -> dict:
    net = result.network
    n_nodes = net.n_nodes
    crossing, fixed = np.zeros(n_nodes, np.int8), np.zeros(n_nodes, np.int8)
    crossing[net.crossing_nodes], fixed[net.fixed_nodes] = 1, 1
    rod_ends = np.array([[r[0], r[-1]] for r in net.rods], dtype=np.int64)
    footprint = np.array(
        [np.column_stack([rod.footprint_ends, np.zeros(2)]) for rod in design.layout.rods]
    )
    return {
        "positions": cf_variable(
            ("node", "xyz"), result.positions, "m", "equilibrium node position"
        ),
        "rest_positions": cf_variable(
            ("node", "xyz"), net.rest_positions, "m", "flat (rest) node position"
        ),
        "node_rod": cf_variable(
            ("node", "slot"), net.node_rods(), "1", "index of a rod through the node (-1: none)"
        ),
        "is_crossing": _flag("node", crossing, "node is a rod crossing (shared by two rods)"),
        "is_fixed": _flag("node", fixed, "node position is prescribed (rod end)"),
        "edge_nodes": cf_variable(
            ("edge", "end"), net.edges, "1", "node indices of the edge, oriented along its rod"
        ),
        "edge_rod": cf_variable("edge", net.edge_rod, "1", "index of the rod the edge belongs to"),
        "rod_label": cf_variable(
            "rod", np.array(net.rod_labels, dtype=str), "1", "rod label (quarter rod and side)"
        ),
        "rod_end_initial": cf_variable(
            ("rod", "end", "xyz"), footprint, "m", "rod end position in the flat footprint"
        ),
        "rod_end_final": cf_variable(
            ("rod", "end", "xyz"),
            result.positions[rod_ends],
            "m",
            "simulated position of the rod's end nodes",
        ),
    }


def _mechanics(result) -> dict:
    out = {
        "axial_strain": cf_variable("edge", result.strain, "1", "axial strain of the edge"),
        "max_abs_strain": cf_variable((), result.max_strain, "1", "largest absolute axial strain"),
        "converged": _flag((), result.converged, "solver converged"),
        "stable": _flag(
            (),
            result.stability.stable,
            "equilibrium is stable (free-DOF Hessian positive definite)",
        ),
        "gc7_ok": _flag((), result.gc7_ok, "GC7: no node below the ground"),
        "iterations": cf_variable(
            (), np.int64(result.iterations), "1", "Newton iterations in total"
        ),
        "steps": cf_variable((), np.int64(result.steps), "1", "continuation or time steps"),
        "n_dofs": cf_variable((), np.int64(result.n_dofs), "1", "degrees of freedom of the model"),
        "n_free": cf_variable((), np.int64(result.n_free), "1", "free degrees of freedom"),
        "residual": cf_variable(
            (),
            result.residual,
            "N",
            "largest free residual force at the end (twist DOFs of the full model: N m)",
        ),
        "force_tolerance": cf_variable(
            (), result.force_tol, "N", "Newton force tolerance applied (force_rtol * EI / L^2)"
        ),
        "z_min": cf_variable((), result.z_min, "m", "lowest node height"),
        "wall_time": cf_variable((), result.wall_time, "s", "wall-clock time of the simulation"),
    }
    for part in ("stretch", "bend", "twist", "spring"):
        out[f"energy_{part}"] = cf_variable(
            (),
            result.energies.get(part, 0.0),
            "J",
            f"{part} energy" + (" of the joint springs" if part == "spring" else ""),
        )
    out["joint_gap"] = cf_variable(
        (),
        result.joint_gap,
        "m",
        "largest distance between the two nodes of a spring joint (0 for shared-node joints)",
    )
    if result.stability.min_eigenvalue is not None:
        out["min_eigenvalue"] = cf_variable(
            (),
            result.stability.min_eigenvalue,
            "N/m",
            "smallest eigenvalue of the free-DOF Hessian",
        )
    return out


def _shape_error(error, target_kind: str) -> dict:
    if error is None:
        return {}
    units = fitness_units(target_kind)
    return {
        "fitness": cf_variable(
            (),
            error.fitness,
            units,
            "fitness of eq. (22), mean |Gamma| / R_eq "
            "with R_eq = (3 V / (2 pi))^(1/3) (text reading)",
        ),
        "fitness_printed_req": cf_variable(
            (),
            error.fitness_printed_req,
            units,
            "fitness of eq. (22) with R_eq = (3/2 pi V)^(1/3) (printed reading)",
        ),
        "mean_distance": cf_variable(
            (), error.mean_distance, "m", "mean node distance to the target"
        ),
        "max_distance": cf_variable(
            (), error.max_distance, "m", "largest node distance to the target"
        ),
        "mean_distance_rel": cf_variable(
            (),
            error.mean_distance_rel,
            "1",
            "mean node distance to the target / R_eq (text reading)",
        ),
        "max_distance_rel": cf_variable(
            (),
            error.max_distance_rel,
            "1",
            "largest node distance to the target / R_eq (text reading)",
        ),
    }


def _design_vars(design, reachability) -> dict:
    units = gene_units(design.gene_names)
    return {
        "genes": cf_variable(
            "gene",
            design.genes,
            "mixed",
            "chromosome (mixed units: radii R_* in m, angles theta_* in rad; "
            "per-gene units in gene_units)",
            gene_units=" ".join(units),
        ),
        "reachability_worst_ratio": cf_variable(
            (),
            reachability.worst_ratio,
            "1",
            "worst ratio of required to available end-to-end distance (> 1: rods must stretch)",
        ),
    }


def _snapshots(result) -> dict:
    if not result.snapshots:
        return {}
    stack = np.stack([p for _, p in result.snapshots])
    return {
        "snapshot_positions": cf_variable(
            ("snapshot", "node", "xyz"), stack, "m", "node positions during the actuation"
        )
    }


def _attrs(result, design, settings, reachability) -> dict:
    target = design.target
    text = settings_json(settings)
    attrs = {
        "Conventions": "CF-1.8",
        "title": f"gridshell forward simulation: {target.name}, {2 * design.n} rods",
        "history": f"{datetime.now(UTC).isoformat(timespec='seconds')} gridshell simulate",
        "source": "gridshell: discrete elastic rods, mapping method for crossings",
        "gridshell_version": gridshell.__version__,
        "numpy_version": np.__version__,
        "scipy_version": scipy.__version__,
        "numba_version": numba.__version__,
        "xarray_version": xr.__version__,
        "target_name": target.name,
        "target_kind": target.kind,
        "target_params": to_json(target.params),
        "boundary_semi_axes": to_json([target.a, target.b]),
        "rods_per_direction": np.int64(design.n),
        "final_angle_reading": design.final_angle_reading,
        "model": result.model,
        "model_reason": result.model_reason,
        "symmetry": result.symmetry,
        "joint": result.joint,
        "solver": settings.solver,
        "reason": result.reason,
        "selection": result.selection or "not recorded",
        "stability_method": result.stability.method,
        "merged_ends": to_json(list(result.network.merged_ends)),
        "constraint_report": design.constraints().summary(),
        "reachability": reachability.summary(),
        "settings": text,
        "settings_sha256": hashlib.sha256(text.encode()).hexdigest(),
    }
    if target.formula is not None:
        attrs["target_formula"] = target.formula
    return attrs


def simulation_dataset(result, design, settings) -> xr.Dataset:
    """Dataset of one simulation of ``design`` with ``settings`` (SI units, no NaN)."""
    reachability = design.reachability()
    data = {
        **_geometry(result, design),
        **_mechanics(result),
        **_shape_error(result.error, design.target.kind),
        **_design_vars(design, reachability),
        **_snapshots(result),
    }
    return xr.Dataset(
        data,
        coords=_coords(result, design, settings),
        attrs=_attrs(result, design, settings, reachability),
    )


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


def flag_text(ds: xr.Dataset, name: str) -> str:
    """A 0/1 flag variable of ``ds`` as "yes"/"no"."""
    return "yes" if int(ds[name]) else "no"


def _shape_lines(ds: xr.Dataset) -> list[str]:
    if "fitness" not in ds:
        return ["fitness: no target"]
    return [
        f"fitness (eq. 22): {float(ds.fitness):.4g} (R_eq text), "
        f"{float(ds.fitness_printed_req):.4g} (R_eq printed) [{ds.fitness.attrs['units']}]",
        f"distance to target: mean {1e3 * float(ds.mean_distance):.3f} mm, "
        f"max {1e3 * float(ds.max_distance):.3f} mm "
        f"({100 * float(ds.mean_distance_rel):.2f} % / {100 * float(ds.max_distance_rel):.2f} %"
        " of R_eq)",
    ]


def result_summary(ds: xr.Dataset) -> str:
    """One-screen text summary of a simulation dataset."""
    a = ds.attrs
    stability = f"{flag_text(ds, 'stable')} ({a['stability_method']})"
    if "min_eigenvalue" in ds:
        stability += f", min eigenvalue {float(ds.min_eigenvalue):.4g} N/m"
    lines = [
        f"{a['title']} ({a['solver']} solver, {a['final_angle_reading']} final angles)",
        f"converged: {flag_text(ds, 'converged')} ({a['reason']}); "
        f"{int(ds.iterations)} iterations in {int(ds.steps)} steps, "
        f"residual {float(ds.residual):.3g} N",
        *_shape_lines(ds),
        f"max |axial strain|: {float(ds.max_abs_strain):.3g}",
        f"min z: {float(ds.z_min):.4g} m (GC7 {'ok' if int(ds.gc7_ok) else 'violated'})",
        f"stable: {stability}",
        f"branch selected by: {a.get('selection', 'not recorded')}",
        f"reachability: {a['reachability']}",
        f"constraints: {a['constraint_report']}",
        f"wall time: {float(ds.wall_time):.3g} s; DOFs: {int(ds.n_dofs)} ({int(ds.n_free)} free)",
        f"model: {a['model']} ({a['model_reason']}); symmetry: {a['symmetry']}",
    ]
    return "\n".join(lines)

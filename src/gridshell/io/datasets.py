"""The result dataset of a forward simulation: one schema, CF attributes, atomic netCDF files.

:func:`simulation_dataset` turns a :class:`~gridshell.simulation.simulate.SimulationResult` into an
``xarray.Dataset`` in SI units. Every variable and coordinate carries ``units`` and
``long_name``; flags are 0/1 integers and structured metadata (target parameters, settings,
merged ends) are JSON strings, because netCDF attributes cannot hold bools, None or dicts.
Variables that would be undefined (fit measures without a target, the smallest eigenvalue when
not computed, snapshots when none were asked for) are omitted rather than filled with NaN.
"""

from __future__ import annotations

import hashlib
from datetime import UTC, datetime

import numba
import numpy as np
import scipy
import xarray as xr

import gridshell
from gridshell.design.design import Design
from gridshell.io.netcdf import cf_variable, fitness_units, gene_units, settings_json, to_json
from gridshell.simulation import LOOP_DISTANCE_REL, SimulationResult, SimulationSettings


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


def _stresses(stresses) -> dict:
    """Stresses per edge, utilisation per edge and rod (where the section has design
    strengths), smallest bending radius per rod (:mod:`gridshell.mechanics.stresses`)."""
    if stresses is None:
        return {}
    out = {
        "edge_axial_stress": cf_variable(
            "edge", stresses.axial, "Pa", "axial stress E * strain (tension positive)"
        ),
        "edge_bending_stress": cf_variable(
            "edge",
            stresses.bending,
            "Pa",
            "largest extreme-fibre bending stress at the edge's ends",
        ),
        "edge_shear_stress": cf_variable(
            "edge", stresses.shear, "Pa", "largest torsional shear stress at the edge's ends"
        ),
        "rod_min_bending_radius": cf_variable(
            "rod",
            stresses.rod_min_bending_radius,
            "m",
            "smallest bending radius of the rod (inf: straight)",
        ),
    }
    if stresses.utilisation is None:
        return out
    rule = "max(|axial| / f_a + bending / f_m, shear / f_v) (EN 1995-1-1 6.17, 6.14)"
    return out | {
        "edge_utilisation": cf_variable("edge", stresses.utilisation, "1", f"utilisation {rule}"),
        "rod_max_utilisation": cf_variable(
            "rod", stresses.rod_max_utilisation, "1", "largest utilisation along the rod"
        ),
        "rod_max_utilisation_edge": cf_variable(
            "rod",
            stresses.rod_max_utilisation_edge,
            "1",
            "index of the edge where the rod's utilisation is largest",
        ),
        "max_utilisation": cf_variable(
            (), stresses.max_utilisation, "1", "largest utilisation of any edge"
        ),
    }


def _distances(fit, prefix: str, where: str, mean: str) -> dict:
    """Mean and largest distance to the target (m, and / R_eq) of the nodes or the stations:
    the ``{prefix}mean_distance`` ... fields of ``fit``."""
    out = {}
    for stat, adjective in (("mean", mean), ("max", "largest")):
        name = f"{prefix}{stat}_distance"
        what = f"{adjective} {where} distance to the target"
        out[name] = cf_variable((), getattr(fit, name), "m", what)
        out[f"{name}_rel"] = cf_variable(
            (), getattr(fit, f"{name}_rel"), "1", f"{what} / R_eq (text reading)"
        )
    return out


def _shape_fit(fit, target_kind: str) -> dict:
    if fit is None:
        return {}
    units = fitness_units(target_kind)
    return {
        "fitness": cf_variable(
            (),
            fit.fitness,
            units,
            "fitness of eq. (22), mean |Gamma| / R_eq "
            "with R_eq = (3 V / (2 pi))^(1/3) (text reading)",
        ),
        "fitness_printed_req": cf_variable(
            (),
            fit.fitness_printed_req,
            units,
            "fitness of eq. (22) with R_eq = (3/2 pi V)^(1/3) (printed reading)",
        ),
        "station_fitness": cf_variable(
            (),
            fit.station_fitness,
            units,
            "fitness of eq. (22) on stations fixed in rest arc length, rest-length mean "
            "|Gamma| / R_eq (text reading): independent of the nodes per cell",
        ),
        **_distances(fit, "", "node", "mean"),
        **_distances(fit, "station_", "station", "rest-length mean"),
        "rod_loop": _flag(
            (),
            fit.loop,
            f"a rod loops: largest station distance above {LOOP_DISTANCE_REL:g} R_eq",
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
        "section": to_json(settings.section.as_dict()),
        "section_description": settings.section.describe(),
        "settings_sha256": hashlib.sha256(text.encode()).hexdigest(),
    }
    if target.formula is not None:
        attrs["target_formula"] = target.formula
    return attrs


def simulation_dataset(
    result: SimulationResult, design: Design, settings: SimulationSettings
) -> xr.Dataset:
    """The result dataset of one forward simulation.

    Parameters
    ----------
    result : SimulationResult
        What :func:`gridshell.simulate` returned for ``design`` with ``settings``.
    design : Design
        The simulated design (genes, layout, constraint and reachability reports).
    settings : SimulationSettings
        The settings used, stored as JSON with their sha256.

    Returns
    -------
    xarray.Dataset
        Node positions, rods, strains, energies, fit to the target, status and stability, in SI
        units with CF ``units``/``long_name``; provenance (code and library versions, settings,
        target) in the attributes. Undefined quantities are omitted, never NaN.
    """
    reachability = design.reachability()
    data = {
        **_geometry(result, design),
        **_mechanics(result),
        **_stresses(result.stresses),
        **_shape_fit(result.fit, design.target.kind),
        **_design_vars(design, reachability),
        **_snapshots(result),
    }
    return xr.Dataset(
        data,
        coords=_coords(result, design, settings),
        attrs=_attrs(result, design, settings, reachability),
    )

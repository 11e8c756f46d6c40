"""Text summaries of result datasets, as the CLI and the job logs print them."""

from __future__ import annotations

import numpy as np
import xarray as xr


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
        f"on stations: fitness {float(ds.station_fitness):.4g}, distance mean "
        f"{1e3 * float(ds.station_mean_distance):.3f} mm, max "
        f"{1e3 * float(ds.station_max_distance):.3f} mm "
        f"({100 * float(ds.station_max_distance_rel):.2f} % of R_eq; rod loop: "
        f"{flag_text(ds, 'rod_loop')})",
    ]


def _stress_lines(ds: xr.Dataset) -> list[str]:
    """The rod, its largest stresses and utilisation (where the dataset has them)."""
    if "edge_bending_stress" not in ds:
        return []
    radius = float(ds.rod_min_bending_radius.min())
    line = (
        f"rod: {ds.attrs.get('section_description', 'not recorded')}; largest stresses: "
        f"bending {float(ds.edge_bending_stress.max()) / 1e6:.4g} MPa, axial "
        f"{float(abs(ds.edge_axial_stress).max()) / 1e6:.4g} MPa, shear "
        f"{float(ds.edge_shear_stress.max()) / 1e6:.4g} MPa; smallest bending radius "
        f"{radius:.4g} m"
    )
    if "max_utilisation" not in ds:
        return [line]
    worst = int(np.argmax(ds.rod_max_utilisation.values))
    return [
        line,
        f"utilisation: max {float(ds.max_utilisation):.4g} (rod {ds.rod_label.values[worst]}, "
        f"edge {int(ds.rod_max_utilisation_edge[worst])})",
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
        *_stress_lines(ds),
        f"min z: {float(ds.z_min):.4g} m (GC7 {'ok' if int(ds.gc7_ok) else 'violated'})",
        f"stable: {stability}",
        f"branch selected by: {a.get('selection', 'not recorded')}",
        f"reachability: {a['reachability']}",
        f"constraints: {a['constraint_report']}",
        f"wall time: {float(ds.wall_time):.3g} s; DOFs: {int(ds.n_dofs)} ({int(ds.n_free)} free)",
        f"model: {a['model']} ({a['model_reason']}); symmetry: {a['symmetry']}",
    ]
    return "\n".join(lines)

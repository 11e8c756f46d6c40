"""Same forward solves from two versions of the code: the check for a change meant to be pure speed.

Solves the four Table 2 designs at 2, 4 and 8 edges per cell and the 26-rod initial Gaussian
design at 4, and either saves the outcomes or compares them with saved ones: the same iteration
counts, steps, status, stability and branch selection, node positions within ``--distance`` (m),
every fitness measure within ``--rtol`` (relative) and the axial strains, bending stresses,
curvatures and least bending radii within ``--rtol`` of their largest. Run ``save`` with the
old code on the path and ``check`` with the new::

    PYTHONPATH=<old>/src python benchmarks/same_results.py save /tmp/reference.pkl
    PYTHONPATH=<new>/src python benchmarks/same_results.py check /tmp/reference.pkl
"""

import argparse
import pickle
import sys

import numpy as np

from gridshell.design.design import Design, paper_design
from gridshell.design.initial_guess import initial_genes
from gridshell.simulation import SimulationSettings, simulate
from gridshell.surfaces import paper_target

EXACT = ("iterations", "steps", "converged", "reason", "stable", "symmetry", "selection")
FITS = (
    "fitness",
    "fitness_printed_req",
    "mean_distance",
    "max_distance",
    "station_fitness",
    "station_mean_distance",
    "station_max_distance",
)
#: Per-edge and per-rod results compared entry by entry (relative to the largest).
FIELDS = ("strain", "bending", "curvature", "rod_min_bending_radius")


def cases():
    """(label, design, edges per cell) of the check cases."""
    for name in ("hemisphere", "paraboloid", "gaussian", "semi-ellipsoid"):
        for nodes_per_cell in (2, 4, 8):
            yield f"{name} {nodes_per_cell}", paper_design(name), nodes_per_cell
    target = paper_target("gaussian")
    yield "26-rod gaussian 4", Design(target, 13, initial_genes(target, 13)), 4


def outcome(design, nodes_per_cell: int) -> dict:
    result = simulate(design, SimulationSettings(nodes_per_cell=nodes_per_cell))
    return {
        "positions": result.positions,
        **{key: getattr(result, key) for key in EXACT if key != "stable"},
        "stable": result.stability.stable,
        **{key: getattr(result.fit, key) for key in FITS},
        "strain": result.strain,
        **{key: getattr(result.stresses, key) for key in FIELDS[1:]},
    }


def differences(old: dict, new: dict, distance: float, rtol: float) -> list[str]:
    """What differs between two outcomes beyond the tolerances, in words."""
    found = [f"{key} {old[key]!r} -> {new[key]!r}" for key in EXACT if old[key] != new[key]]
    gap = float(np.linalg.norm(old["positions"] - new["positions"], axis=1).max())
    if gap > distance:
        found.append(f"nodes up to {gap:.3g} m apart")
    for key in FITS:
        if abs(new[key] - old[key]) > rtol * abs(old[key]):
            found.append(f"{key} {old[key]!r} -> {new[key]!r}")
    for key in FIELDS:
        finite = np.isfinite(old[key])
        if not np.array_equal(finite, np.isfinite(new[key])):
            found.append(f"{key}: other entries finite")
            continue
        gap = np.abs(new[key][finite] - old[key][finite]).max(initial=0.0)
        if gap > rtol * np.abs(old[key][finite]).max(initial=0.0):
            found.append(f"{key} up to {gap:.3g} apart")
    return found


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=("save", "check"))
    parser.add_argument("path")
    parser.add_argument("--distance", type=float, default=1e-12, help="m")
    parser.add_argument("--rtol", type=float, default=1e-12)
    args = parser.parse_args()
    outcomes = {label: outcome(design, k) for label, design, k in cases()}
    if args.mode == "save":
        with open(args.path, "wb") as file:
            pickle.dump(outcomes, file)
        return 0
    with open(args.path, "rb") as file:
        reference = pickle.load(file)  # written by this script
    failed = False
    for label, old in reference.items():
        found = differences(old, outcomes[label], args.distance, args.rtol)
        failed |= bool(found)
        print(f"{label:20s} {'; '.join(found) if found else 'same'}")
    return int(failed)


if __name__ == "__main__":
    sys.exit(main())

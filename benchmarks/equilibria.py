"""Static against dynamic on multistable designs: which stable equilibrium each one reaches.

For a few designs with more than one stable equilibrium (area-based initial guesses, the Fig. 9
scene), the default static continuation (upward bias) and the paper's dynamic protocol: total
energy, stability, z_min, the largest node distance between the two end states (to the nearest
mirror image) and the fitness of eq. (22). Writes ``equilibria.csv`` and ``equilibria.md``.

    python benchmarks/equilibria.py [--out results/benchmarks]
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from gridshell.design.design import Design
from gridshell.design.initial_guess import initial_genes
from gridshell.mechanics.network import gridshell_network
from gridshell.simulation import SimulationSettings, simulate_network
from gridshell.simulation.comparison import mirror_node_distances
from gridshell.simulation.equilibria import total_energy
from gridshell.studies.joint_methods import scene_network
from gridshell.surfaces import paper_target


def guess(target: str, n: int):
    """Network and target of the area-based initial design of ``target`` with n rods per
    direction, at the default resolution."""
    design = Design(paper_target(target), n, initial_genes(paper_target(target), n))
    settings = SimulationSettings()
    return gridshell_network(
        design.layout, settings.nodes_per_cell, settings.min_end_fraction
    ), design.target


#: label -> () -> (network, target or None)
CASES = {
    "Gaussian initial guess, 10 rods": lambda: guess("gaussian", 5),
    "semi-ellipsoid initial guess, 10 rods": lambda: guess("semi-ellipsoid", 5),
    "Gaussian initial guess, 26 rods": lambda: guess("gaussian", 13),
    "Fig. 9 scene, 4 edges per cell": lambda: (scene_network(4, "shared"), None),
}


def fitness(result) -> float:
    return float("nan") if result.fit is None else float(result.fit.fitness)


def row(label: str) -> dict:
    network, target = CASES[label]()
    static = simulate_network(network, SimulationSettings(), target)
    dynamic = simulate_network(network, SimulationSettings(solver="dynamic"), target)
    distance = mirror_node_distances(
        static.network, static.positions, dynamic.network, dynamic.positions
    ).max()
    return {
        "design": label,
        "static energy [J]": total_energy(static),
        "dynamic energy [J]": total_energy(dynamic),
        "both stable": bool(static.stability.stable and dynamic.stability.stable),
        "static z_min [mm]": 1e3 * static.z_min,
        "dynamic z_min [mm]": 1e3 * dynamic.z_min,
        "max node distance [mm]": 1e3 * float(distance),
        "static fitness": fitness(static),
        "dynamic fitness": fitness(dynamic),
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/benchmarks"))
    args = parser.parse_args(argv)
    rows = []
    for label in CASES:
        rows.append(row(label))
        print(f"{label}: {rows[-1]}", flush=True)
    table = pd.DataFrame(rows).replace({np.nan: None})
    args.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "equilibria.csv", index=False)
    markdown = table.to_markdown(index=False, floatfmt=".5g", missingval="–")
    (args.out / "equilibria.md").write_text(markdown + "\n", encoding="utf-8")
    print(markdown)


if __name__ == "__main__":
    main()

"""How many stations, and which interpolation: the station fitness of the Table 2 designs.

For each Table 2 design and resolution K (edges per grid cell), the station mean of eq. (22)
(:mod:`gridshell.mechanics.stations`) with several station counts per rod, relative to the
finest count at the same K (the quadrature error of the count), and with linear instead of
cubic-spline interpolation between the nodes, relative to the spline at the default count
(the interpolation error). Also the node mean and the default station mean, relative to the
finest K (the error of each resolution under both measures). Writes ``stations.csv`` and
``stations.md``.

    python benchmarks/stations.py [--out results/benchmarks]
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from gridshell.design.design import paper_design
from gridshell.mechanics.stations import rod_knots, rod_stations, station_count
from gridshell.simulation import SimulationSettings, simulate
from gridshell.simulation.shape_fit import station_fitness
from gridshell.surfaces import PAPER_TARGETS

RESOLUTIONS = (2, 4, 8, 32, 64)
COUNTS = (41, 81, 321, 641)  # per rod, next to the default (161 for 10 rods)


def linear_positions(network, positions, stations) -> np.ndarray:
    """Station positions (S, 3) interpolated linearly between the nodes in rest arc length."""
    parts = []
    for r, (rod, knots) in enumerate(zip(network.rods, rod_knots(network), strict=True)):
        at = stations.arc[stations.rod == r]
        parts.append(np.column_stack([np.interp(at, knots, positions[rod, k]) for k in range(3)]))
    return np.concatenate(parts)


def rows(name: str) -> list[dict]:
    design = paper_design(name)
    target = design.target
    results = {k: simulate(design, SimulationSettings(nodes_per_cell=k)) for k in RESOLUTIONS}
    finest = results[RESOLUTIONS[-1]].fit
    out = []
    for k, result in results.items():
        net, positions, fit = result.network, result.positions, result.fit
        finest_count = station_fitness(positions, target, net, rod_stations(net, COUNTS[-1]))
        linear = rod_stations(net)
        radius = target.equivalent_radius("text")
        gamma = np.abs(target.residual(linear_positions(net, positions, linear)))
        row = {
            "target": name,
            "K": k,
            "converged": result.converged,
            "node fitness": fit.fitness,
            "station fitness": fit.station_fitness,
            "node err vs finest K [%]": 100 * abs(fit.fitness / finest.fitness - 1),
            "station err vs finest K [%]": 100
            * abs(fit.station_fitness / finest.station_fitness - 1),
            "linear vs spline [%]": 100 * (linear.mean(gamma) / radius / fit.station_fitness - 1),
        }
        for count in (*COUNTS[:-1], station_count(net)):
            value = station_fitness(positions, target, net, rod_stations(net, count))
            row[f"{count} per rod vs {COUNTS[-1]} [%]"] = 100 * (value / finest_count - 1)
        out.append(row)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/benchmarks"))
    args = parser.parse_args()
    table = pd.DataFrame([r for name in PAPER_TARGETS for r in rows(name)])
    args.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "stations.csv", index=False)
    (args.out / "stations.md").write_text(
        table.to_markdown(index=False, floatfmt=".3g") + "\n", encoding="utf-8"
    )
    print(table.to_string())


if __name__ == "__main__":
    main()

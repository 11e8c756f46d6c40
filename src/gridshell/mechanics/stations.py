"""Stations: points fixed along each rod's rest arc length, the same at every resolution.

A measure averaged over the nodes (the fitness of eq. 22) changes with ``nodes_per_cell``
because the nodes it samples change. Stations do not: each rod gets ``count`` stations equally
spaced in rest arc length from its one real end to the other (``RodNetwork.rod_rest_ends``, so
a rod end stub merged into its crossing at one resolution does not move them), and ``count``
depends only on the rod count (:func:`station_count`). A fixed count per rod, rather than a
fixed spacing, keeps every station a continuous function of the genes: when a rod grows its
stations spread, none appears or disappears, so a station measure has no jumps for a search
or a gradient to trip on.

A station's position is interpolated from the rod's node positions by the natural cubic spline
in rest arc length of :func:`gridshell.mechanics.prolongation.natural_splines`, as a coarse
equilibrium is carried onto a finer grid; a merged end's crossing node, prescribed at the rod
end's final position, stands for the rod end (its knot sits at the end's rest arc length).

Station weights are the trapezoid rule in rest arc length (m), so a weighted station mean is
the mean along the rods' rest length: the limit the node mean tends to as the grid is refined
when every rod has the same edge length (a grid with different spacings along x and y, such as
the semi-ellipsoid's, has denser nodes on one family of rods, and its node mean keeps that
weighting at every resolution).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gridshell.mechanics.network import RodNetwork
from gridshell.mechanics.prolongation import natural_splines_at

#: Stations per rod per rod of the grid: ``count = STATIONS_PER_ROD_COUNT * len(rods) + 1``.
#: A rod of a 2n-rod grid crosses at most n others and spans about n + 1 cells, so each cell
#: of the longest rod holds about 2n / (n + 1) * STATIONS_PER_ROD_COUNT stations (27 for 10
#: rods), shorter rods more.
STATIONS_PER_ROD_COUNT = 16


@dataclass(frozen=True)
class Stations:
    """Stations of a network: ``rod`` (S,) the rod of each, ``arc`` (S,) its rest arc length
    from the rod's first end (m), ``weights`` (S,) the rest length it stands for (m, the
    trapezoid rule; a rod's weights add up to its rest length). Ordered rod by rod."""

    rod: np.ndarray
    arc: np.ndarray
    weights: np.ndarray

    def __len__(self) -> int:
        return len(self.arc)

    def mean(self, values: np.ndarray) -> float:
        """Rest-length mean of per-station ``values`` (S,)."""
        return float(np.sum(self.weights * values) / np.sum(self.weights))


def station_count(network: RodNetwork) -> int:
    """Stations per rod of ``network``: ``STATIONS_PER_ROD_COUNT`` per rod of the grid, plus
    one (a function of the rod count only, not of ``nodes_per_cell``)."""
    return STATIONS_PER_ROD_COUNT * len(network.rods) + 1


def rod_lengths(network: RodNetwork) -> np.ndarray:
    """Rest length of each rod from end to end (m), merged end stubs included."""
    ends = network.rod_rest_ends
    return np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)


def rod_stations(network: RodNetwork, count: int | None = None) -> Stations:
    """``count`` stations per rod (default :func:`station_count`), equally spaced in rest arc
    length from end to end, with their trapezoid weights."""
    count = station_count(network) if count is None else count
    if isinstance(count, bool) or int(count) != count or count < 2:
        raise ValueError(f"stations per rod must be an integer >= 2, got {count!r}")
    count = int(count)
    lengths = rod_lengths(network)
    unit = np.linspace(0.0, 1.0, count)
    share = np.full(count, 1.0 / (count - 1))
    share[[0, -1]] *= 0.5
    return Stations(
        rod=np.repeat(np.arange(len(lengths)), count),
        arc=np.outer(lengths, unit).ravel(),
        weights=np.outer(lengths, share).ravel(),
    )


def station_positions(network: RodNetwork, positions: np.ndarray, stations: Stations) -> np.ndarray:
    """Positions (S, 3) of the ``stations`` (m) on the state ``positions`` (N, 3) of
    ``network``: per rod, the natural cubic spline through its nodes in rest arc length."""
    positions = np.asarray(positions, dtype=float)
    if positions.shape != (network.n_nodes, 3):
        raise ValueError(f"positions have shape {positions.shape}, expected ({network.n_nodes}, 3)")
    nodes, knots, sizes = network.derived("rod_knots", _rod_knots)
    return natural_splines_at(knots, positions[nodes], sizes, stations.arc, stations.rod)


def rod_knots(network: RodNetwork) -> list[np.ndarray]:
    """Per rod, the rest arc length of its nodes from its first end (m): the interpolation
    knots. A merged end's crossing node, prescribed at the rod end's final position, stands for
    the rod end, so its knot sits at the end. Found once per network; the arrays are
    read-only."""
    _, knots, sizes = network.derived("rod_knots", _rod_knots)
    return np.split(knots, np.cumsum(sizes)[:-1])


def _rod_knots(network: RodNetwork) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rods' nodes one rod after the other (n,), their knots (n,) and the rods' node
    counts (R,)."""
    lengths = rod_lengths(network)
    sizes = np.array([len(rod) for rod in network.rods])
    nodes = np.concatenate(network.rods)
    rod = np.repeat(np.arange(len(sizes)), sizes)
    start, end = network.rod_rest_ends[:, 0], network.rod_rest_ends[:, 1]
    direction = (end - start) / lengths[:, None]
    s = np.einsum("ij,ij->i", network.rest_positions[nodes] - start[rod], direction[rod])
    last = np.cumsum(sizes) - 1
    s[last - sizes + 1], s[last] = 0.0, lengths
    steps = np.diff(s)
    steps[last[:-1]] = 1.0  # from one rod's last node to the next rod's first
    if np.any(steps <= 0):
        r = int(rod[np.argmax(steps <= 0)])
        raise ValueError(f"nodes of rod {r} are not ordered along its rest line")
    s.flags.writeable = False
    return nodes, s, sizes

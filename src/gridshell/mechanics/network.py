"""Discrete rod network of a gridshell: nodes, edges, bending stencils, prescribed ends.

Crossings follow the mapping method of the paper (section 3.2): a crossing is ONE node shared by
both rods, so forces add there and the rods rotate freely about it (no bending or twisting
coupling between the two rods). Each grid cell of a rod is split into ``nodes_per_cell`` edges;
the segment from the last crossing to a rod end gets ``ceil(nodes_per_cell * length / cell)``
edges (at least one). A segment shorter than ``min_end_fraction`` of a nominal edge would make
the system needlessly stiff, so that rod end is merged into its crossing: the crossing node is
then prescribed (its start position moves by less than that fraction of an edge) and the merge
is listed in :attr:`RodNetwork.merged_ends`.

With ``joint="spring"`` (the spring methods of section 3.2) each crossing is instead TWO
coincident nodes, one on each rod, listed in :attr:`RodNetwork.spring_pairs`; the rods then
share no node and are joined only by the spring energy of
:mod:`gridshell.mechanics.energies.spring`.

Only the first and last node of each rod are prescribed (moved from the footprint onto the final
boundary); all other positions are free. Lengths in metres.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gridshell.design.layout import GridLayout
from gridshell.solvers.assembly import graph_pattern, reverse_cuthill_mckee_of

NETWORK_JOINTS = ("shared", "spring")


@dataclass(frozen=True)
class RodNetwork:
    """Topology and rest geometry of a network of rods sharing nodes.

    ``rods[r]`` lists rod r's node indices in order; edges are oriented along their rod.
    ``stencils`` are the interior-node triplets (previous, node, next) of each rod with their two
    edge indices in ``stencil_edges``; ``voronoi_lengths`` are the rest Voronoi lengths (m).
    ``fixed_nodes`` are prescribed, moving from ``fixed_start`` to ``fixed_final`` (m).
    ``spring_pairs`` (c, 2) lists the node pairs joined by a spring (empty for shared nodes).
    ``rod_rest_ends`` (R, 2, 3) holds where each rod really ends in the flat state (m): its end
    nodes' rest positions, except for an end merged into its crossing, whose stub the network
    drops; it is the same at every ``nodes_per_cell``.
    """

    rest_positions: np.ndarray  # (N, 3)
    rods: tuple[np.ndarray, ...]
    edges: np.ndarray  # (m, 2)
    edge_rod: np.ndarray  # (m,)
    rest_lengths: np.ndarray  # (m,)
    stencils: np.ndarray  # (s, 3)
    stencil_edges: np.ndarray  # (s, 2)
    stencil_rod: np.ndarray  # (s,)
    voronoi_lengths: np.ndarray  # (s,)
    fixed_nodes: np.ndarray  # (f,)
    fixed_start: np.ndarray  # (f, 3)
    fixed_final: np.ndarray  # (f, 3)
    crossing_nodes: np.ndarray  # (c,)
    rod_labels: tuple[str, ...] = ()
    merged_ends: tuple[str, ...] = ()
    spring_pairs: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    rod_rest_ends: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 3)))

    @property
    def n_nodes(self) -> int:
        return len(self.rest_positions)

    def derived(self, key, compute: Callable[[RodNetwork], Any]):
        """``compute(self)``, evaluated on the first call with ``key`` and kept with the network
        (which does not change after it is built): for what several stages of a solve derive
        from the same network, e.g. its mirror symmetry group."""
        cache = self.__dict__.setdefault("_derived", {})  # not a field: eq, repr, replace ignore it
        if key not in cache:
            cache[key] = compute(self)
        return cache[key]

    @property
    def n_edges(self) -> int:
        return len(self.edges)

    @property
    def free_nodes(self) -> np.ndarray:
        """The nodes that are not prescribed, in order (read-only; found once)."""
        return self.derived("free_nodes", _free_nodes)

    def node_rods(self) -> np.ndarray:
        """(N, 2) indices of the (up to two) rods through each node, -1 where none."""
        out = np.full((self.n_nodes, 2), -1, dtype=np.int64)
        for r, nodes in enumerate(self.rods):
            slot = (out[nodes, 0] >= 0).astype(np.int64)
            out[nodes, slot] = r
        return out

    def node_lengths(self) -> np.ndarray:
        """Rest length of rod attributed to each node (half of each adjacent edge), m."""
        share = np.zeros(self.n_nodes)
        np.add.at(share, self.edges[:, 0], 0.5 * self.rest_lengths)
        np.add.at(share, self.edges[:, 1], 0.5 * self.rest_lengths)
        return share

    def prescribed_positions(self, fraction: float) -> np.ndarray:
        """Positions of the fixed nodes after ``fraction`` (0..1) of the actuation (m)."""
        return self.fixed_start + fraction * (self.fixed_final - self.fixed_start)


def _free_nodes(network: RodNetwork) -> np.ndarray:
    mask = np.ones(network.n_nodes, dtype=bool)
    mask[network.fixed_nodes] = False
    free = np.flatnonzero(mask)
    free.flags.writeable = False
    return free


def network_from_polylines(
    positions: np.ndarray,
    rods: list[np.ndarray],
    fixed_nodes: np.ndarray,
    fixed_final: np.ndarray,
    crossing_nodes: np.ndarray | None = None,
    rod_labels: tuple[str, ...] = (),
    merged_ends: tuple[str, ...] = (),
    spring_pairs: np.ndarray | None = None,
    rod_rest_ends: np.ndarray | None = None,
) -> RodNetwork:
    """Build a network from node positions and each rod's ordered node list.

    ``rod_rest_ends`` (R, 2, 3): where the rods end in the flat state (m), when that is not at
    their end nodes (merged end stubs); default: their end nodes. Nodes are renumbered by
    reverse Cuthill-McKee on the node graph so that the stiffness matrix has a small bandwidth
    and factorises cheaply.
    """
    positions = np.asarray(positions, dtype=float)
    rods = [np.asarray(r, dtype=np.int64) for r in rods]
    edges, edge_rod, stencils, stencil_edges, stencil_rod = _elements(rods)
    order = _bandwidth_order(len(positions), edges, stencils)
    new_index = np.empty_like(order)
    new_index[order] = np.arange(len(order))
    positions = positions[order]
    rods = [new_index[r] for r in rods]
    edges, stencils = (new_index[e].astype(np.int64) for e in (edges, stencils))
    fixed_nodes = new_index[np.asarray(fixed_nodes, dtype=np.int64)]
    crossing = (
        new_index[np.asarray(crossing_nodes, dtype=np.int64)]
        if crossing_nodes is not None
        else np.zeros(0, dtype=np.int64)
    )
    pairs = (
        new_index[np.asarray(spring_pairs, dtype=np.int64)].reshape(-1, 2)
        if spring_pairs is not None
        else np.zeros((0, 2), dtype=np.int64)
    )

    ends = (
        np.array([positions[[r[0], r[-1]]] for r in rods]).reshape(-1, 2, 3)
        if rod_rest_ends is None
        else np.asarray(rod_rest_ends, dtype=float)
    )
    if ends.shape != (len(rods), 2, 3):
        raise ValueError(f"rod_rest_ends has shape {ends.shape}, expected ({len(rods)}, 2, 3)")
    rest = np.linalg.norm(positions[edges[:, 1]] - positions[edges[:, 0]], axis=1)
    if np.any(rest <= 0):
        raise ValueError("rod network has an edge of zero rest length")
    voronoi = 0.5 * (rest[stencil_edges[:, 0]] + rest[stencil_edges[:, 1]])
    return RodNetwork(
        rest_positions=positions,
        rods=tuple(rods),
        edges=edges,
        edge_rod=edge_rod,
        rest_lengths=rest,
        stencils=stencils,
        stencil_edges=stencil_edges,
        stencil_rod=stencil_rod,
        voronoi_lengths=voronoi,
        fixed_nodes=fixed_nodes,
        fixed_start=positions[fixed_nodes].copy(),
        fixed_final=np.asarray(fixed_final, dtype=float).reshape(-1, 3),
        crossing_nodes=crossing,
        rod_labels=tuple(rod_labels),
        merged_ends=tuple(merged_ends),
        spring_pairs=pairs,
        rod_rest_ends=ends,
    )


def _elements(rods: list[np.ndarray]) -> tuple[np.ndarray, ...]:
    """Edges (m, 2) along each rod in order, their rods (m,), bending stencils (s, 3), the
    stencils' two edges (s, 2) and their rods (s,), all int64: from the rods' nodes one rod
    after the other, where an edge starts at every node but a rod's last and a stencil is
    centred on every node but a rod's first and last."""
    sizes = np.array([len(r) for r in rods], dtype=np.int64)
    nodes = np.concatenate([*rods, np.zeros(0, dtype=np.int64)])
    rod = np.repeat(np.arange(len(rods), dtype=np.int64), sizes)
    end = np.cumsum(sizes)[sizes > 0]  # one past each rod's last node
    starts = np.ones(len(nodes), dtype=bool)
    starts[end - 1] = False
    inner = starts.copy()
    inner[end - sizes[sizes > 0]] = False
    e, c = np.flatnonzero(starts), np.flatnonzero(inner)
    before = np.cumsum(starts)[c - 1] - 1  # the edge from the node before each stencil's centre
    return (
        np.stack([nodes[e], nodes[e + 1]], axis=1),
        rod[e],
        np.stack([nodes[c - 1], nodes[c], nodes[c + 1]], axis=1),
        np.stack([before, before + 1], axis=1),
        rod[c],
    )


def _bandwidth_order(n_nodes: int, edges: np.ndarray, stencils: np.ndarray) -> np.ndarray:
    """Reverse Cuthill-McKee order of the node graph (nodes joined by edges or stencils)."""
    ij = np.concatenate([edges, stencils[:, [0, 2]]])
    i, j = np.concatenate([ij[:, 0], ij[:, 1]]), np.concatenate([ij[:, 1], ij[:, 0]])
    return reverse_cuthill_mckee_of(*graph_pattern(n_nodes, i, j), n_nodes)  # both directions


def single_rod_network(start, end, n_edges: int, final_start=None, final_end=None) -> RodNetwork:
    """A straight rod of ``n_edges`` equal edges from ``start`` to ``end`` (m), ends prescribed."""
    start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    if n_edges < 2:
        raise ValueError(f"a rod needs at least 2 edges, got {n_edges}")
    s = np.linspace(0.0, 1.0, n_edges + 1)[:, None]
    positions = start + s * (end - start)
    final = np.stack(
        [start if final_start is None else final_start, end if final_end is None else final_end]
    )
    return network_from_polylines(
        positions, [np.arange(n_edges + 1)], np.array([0, n_edges]), final
    )


def gridshell_network(
    layout: GridLayout,
    nodes_per_cell: int = 4,
    min_end_fraction: float = 0.05,
    joint: str = "shared",
) -> RodNetwork:
    """Rod network of a gridshell layout; ``joint`` is "shared" (mapping method) or "spring"
    (two coincident nodes per crossing), see the module docstring."""
    if joint not in NETWORK_JOINTS:
        raise ValueError(f"unknown network joint {joint!r}; expected one of {NETWORK_JOINTS}")
    if (
        isinstance(nodes_per_cell, bool)
        or int(nodes_per_cell) != nodes_per_cell
        or nodes_per_cell < 1
    ):
        raise ValueError(f"nodes_per_cell must be an integer >= 1, got {nodes_per_cell!r}")
    if not 0.0 <= min_end_fraction < 1.0:
        raise ValueError(f"min_end_fraction must lie in [0, 1), got {min_end_fraction!r}")
    nodes_per_cell = int(nodes_per_cell)
    _check_layout(layout)
    n_crossings = len(layout.crossing_points)
    crossing_node = list(range(n_crossings))
    partner = (  # the y-rod's node at each crossing
        list(range(n_crossings, 2 * n_crossings)) if joint == "spring" else crossing_node
    )
    rod_crossings: dict[int, list[tuple[float, int]]] = {r: [] for r in range(len(layout.rods))}
    crossed = np.asarray(layout.crossings, dtype=np.int64).reshape(-1, 2)  # (x-rod, y-rod)
    axis = np.array([rod.axis for rod in layout.rods], dtype=np.int64)
    # each crossing's coordinate along both its rods, as Python floats (cheap to sort)
    along = layout.crossing_points[np.arange(len(crossed))[:, None], axis[crossed]]
    for c, ((ia, ib), (sa, sb)) in enumerate(zip(crossed.tolist(), along.tolist(), strict=True)):
        rod_crossings[ia].append((sa, crossing_node[c]))
        rod_crossings[ib].append((sb, partner[c]))

    d_x, d_y = layout.spacing
    points = layout.crossing_points  # the positions of the crossing nodes: one or two each
    points = np.concatenate([points, points]) if joint == "spring" else points
    nodes = _NewNodes(len(points))
    rods, fixed, finals, merged = [], [], [], []
    for r, rod in enumerate(layout.rods):
        edge = (d_y if rod.axis == 0 else d_x) / nodes_per_cell  # crossings are a cell apart
        stations = sorted(rod_crossings[r])  # (coordinate, node)
        for side, along in ((0, -rod.half_length), (1, rod.half_length)):
            nearest = (stations[0] if side == 0 else stations[-1]) if stations else None
            gap = abs(along - nearest[0]) if nearest else np.inf
            if gap < min_end_fraction * edge and nearest[1] not in fixed:
                end_node = nearest[1]  # merge a negligible stub into the crossing
                merged.append(
                    f"{rod.label}{'-' if side == 0 else '+'} end {gap:.3g} m from "
                    "its crossing: merged into it"
                )
            else:
                end_node = nodes.end(rod.footprint_ends[side])
                stations.insert(0 if side == 0 else len(stations), (along, end_node))
            fixed.append(end_node)
            finals.append([*rod.final_ends[side], 0.0])
        rods.append(nodes.rod(rod, stations, edge))
    pairs = np.array([crossing_node, partner], dtype=np.int64).T if joint == "spring" else None
    crossings = crossing_node + partner if joint == "spring" else crossing_node
    return network_from_polylines(
        nodes.positions(points),
        rods,
        np.array(fixed),
        np.array(finals),
        np.array(crossings),
        tuple(r.label for r in layout.rods),
        tuple(merged),
        pairs,
        np.array([[[*xy, 0.0] for xy in rod.footprint_ends] for rod in layout.rods]),
    )


class _NewNodes:
    """The nodes a network adds after its ``first`` (crossing) nodes, numbered in the order
    they are added: rod ends and, between each two stations of a rod, nodes equally spaced at
    about an edge apart. Their flat positions (z = 0, m) are computed in one pass at the end."""

    def __init__(self, first: int):
        self._count = first
        self._ends: list[tuple[int, np.ndarray]] = []  # (node, xy)
        self._gaps: list[tuple[int, int, float, float, float, int]] = []

    def end(self, xy) -> int:
        """A new node at ``xy`` (2,), m: its index."""
        self._ends.append((self._count, xy))
        self._count += 1
        return self._count - 1

    def rod(self, rod, stations: list[tuple[float, int]], edge: float) -> np.ndarray:
        """The nodes of ``rod`` in order: its ``stations`` (coordinate along the rod, node) and
        new nodes between each two, ``ceil(gap / edge)`` edges per gap (at least one)."""
        out = [stations[0][1]]
        for (s0, _), (s1, node) in itertools.pairwise(stations):
            count = max(1, math.ceil((s1 - s0) / edge - 1e-9))  # edges in this gap
            self._gaps.append((self._count, rod.axis, rod.offset, s0, s1, count))
            out += range(self._count, self._count + count - 1)
            out.append(node)
            self._count += count - 1
        return np.array(out, dtype=np.int64)

    def positions(self, first_xy: np.ndarray) -> np.ndarray:
        """(N, 3) positions of all nodes (m), the first ones at ``first_xy`` (k, 2)."""
        out = np.zeros((self._count, 3))
        out[: len(first_xy), :2] = first_xy
        if self._ends:
            index, xy = zip(*self._ends, strict=True)
            out[list(index), :2] = xy
        if self._gaps:
            start, axis, offset, s0, s1, count = map(np.array, zip(*self._gaps, strict=True))
            inner = count - 1
            gap = np.repeat(np.arange(len(s0)), inner)
            step = np.arange(1, len(gap) + 1) - np.repeat(np.cumsum(inner) - inner, inner)
            node = start[gap] + step - 1
            along = step * ((s1 - s0) / count)[gap] + s0[gap]  # as np.linspace(s0, s1, ...)
            out[node, axis[gap]] = along
            out[node, 1 - axis[gap]] = offset[gap]
        return out


def _check_layout(layout: GridLayout) -> None:
    """Reject layouts no rod network can represent (zero spacing, rods of no length)."""
    d_x, d_y = layout.spacing
    if not (np.isfinite(d_x) and np.isfinite(d_y) and d_x > 0 and d_y > 0):
        raise ValueError(
            f"grid spacing must be positive and finite, got d_x={d_x:.6g} m, "
            f"d_y={d_y:.6g} m (check R_x2, theta_x2, R_y2, theta_y2)"
        )
    for rod in layout.rods:
        if not (np.isfinite(rod.half_length) and rod.half_length > 0):
            raise ValueError(
                f"rod {rod.label} has half length {rod.half_length:.6g} m; "
                "it must be positive and finite"
            )

"""Derivatives of a gridshell network's rest geometry and prescribed ends with respect to the
genes, and how far each gene may move before the network changes topology.

For a fixed topology the network of :func:`~gridshell.mechanics.network.gridshell_network` is
linear in the layout quantities: every node lies on its rod's line (the rod's offset), a crossing
node at the crossing rod's offset, an end node at plus or minus the half length, and the nodes
between two such stations at fixed fractions of the way (``linspace``). So the derivative of each
rest position is exactly that combination of the layout derivatives
(:class:`~gridshell.design.layout_derivatives.LayoutDerivatives`); those of the rest lengths
follow from dL = t . (dx_1 - dx_0) with t the rest tangent, those of the Voronoi lengths as
their mean, and the prescribed final positions are the rods' final end points.

The topology changes, and the rest geometry jumps, where a rod end's stub (from its last
crossing to its end, ``rho`` nominal edges long) crosses the merge threshold
(``min_end_fraction``) or a whole number of edges (the edge count is ``ceil(rho)``), or where
two rods start or stop crossing. :func:`topology_margins` gives, per gene, the first-order change
of that gene that reaches the nearest such event, and names it.

The centreline energy depends on the rest geometry only through the rest lengths and the rest
Voronoi lengths; :func:`gradient_rest_derivatives` gives the mixed second derivatives of its
gradient with respect to both (the kernels beside the energies), which the equilibrium's
sensitivity needs besides the Hessian.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix

from gridshell.design.layout_derivatives import LayoutDerivatives
from gridshell.mechanics.centreline import CentrelineModel
from gridshell.mechanics.energies.bending import bend_voronoi_derivatives
from gridshell.mechanics.energies.stretching import stretch_rest_length_derivatives
from gridshell.mechanics.network import RodNetwork
from gridshell.solvers.dofmap import node_dofs


@dataclass(frozen=True)
class RestDerivatives:
    """Derivatives (last axis: genes) of the network's rest positions (N, 3, G), rest lengths
    (m, G), rest Voronoi lengths (s, G), prescribed final positions (f, 3, G) and the rods' real
    rest ends ``rod_rest_ends`` (R, 2, 3, G); m per gene unit."""

    positions: np.ndarray
    rest_lengths: np.ndarray
    voronoi_lengths: np.ndarray
    fixed_final: np.ndarray
    rod_rest_ends: np.ndarray


@dataclass(frozen=True)
class TopologyMargins:
    """Per gene: the first-order change (gene units, inf if none) that reaches the nearest
    topology change of the network, and that change in words."""

    margins: np.ndarray
    events: tuple[str, ...]


def _check_built_from(network: RodNetwork, d: LayoutDerivatives) -> None:
    """ValueError unless ``network`` has the rods, crossings and ends of ``d.layout``."""
    layout = d.layout
    rods = layout.rods
    n_crossings = len(layout.crossings)
    problem = ""
    if len(network.rods) != len(rods) or len(network.fixed_nodes) != 2 * len(rods):
        problem = f"{len(network.rods)} rods, {len(network.fixed_nodes)} ends"
    elif len(network.crossing_nodes) not in (n_crossings, 2 * n_crossings):
        problem = f"{len(network.crossing_nodes)} crossing nodes"
    else:
        finals = np.array([rod.final_ends for rod in rods]).reshape(-1, 2)
        copies = len(network.crossing_nodes) // max(n_crossings, 1)
        at = network.rest_positions[network.crossing_nodes, :2]
        if np.abs(network.fixed_final[:, :2] - finals).max(initial=0.0) > 1e-12:
            problem = "other final end points"
        elif np.abs(at - np.tile(layout.crossing_points, (copies, 1))).max(initial=0.0) > 1e-12:
            problem = "crossings elsewhere"
    if problem:
        raise ValueError(
            f"the network ({problem}) was not built from this layout ({len(rods)} rods, "
            f"{n_crossings} crossings)"
        )


def rest_derivatives(network: RodNetwork, d: LayoutDerivatives) -> RestDerivatives:
    """Exact derivatives of ``network``'s rest geometry from those of its layout (see module).

    ``network`` must have been built from ``d.layout`` (by ``gridshell_network``, any
    resolution and joint); ValueError otherwise.
    """
    _check_built_from(network, d)
    layout, rest = d.layout, network.rest_positions
    n_genes = len(d.gene_names)
    dx = np.zeros((network.n_nodes, 3, n_genes))
    crossing_nodes = network.crossing_nodes
    crossing = np.arange(len(crossing_nodes)) % max(len(layout.crossings), 1)
    is_crossing = np.zeros(network.n_nodes, dtype=bool)
    is_crossing[crossing_nodes] = True
    x_rod, y_rod = layout.crossings[crossing].T if len(crossing) else ([], [])
    dx[crossing_nodes, 0] = d.offsets[y_rod]  # a crossing lies at x = the y-rod's offset
    dx[crossing_nodes, 1] = d.offsets[x_rod]
    d_ends = np.zeros((len(layout.rods), 2, 3, n_genes))
    for r, (rod, chain) in enumerate(zip(layout.rods, network.rods, strict=True)):
        a = rod.axis
        along = rest[chain, a]
        station = is_crossing[chain].copy()
        d_station = dx[chain, a].copy()
        for end, sign in ((0, -1.0), (-1, 1.0)):
            if not station[end]:
                station[end], d_station[end] = True, sign * d.half_lengths[r]
        stations = np.flatnonzero(station)
        k = np.clip(np.searchsorted(stations, np.arange(len(chain)), "right") - 1, 0, None)
        k = np.minimum(k, len(stations) - 2)
        lo, hi = stations[k], stations[k + 1]
        w = ((along - along[lo]) / (along[hi] - along[lo]))[:, None]
        dx[chain, a] = (1.0 - w) * d_station[lo] + w * d_station[hi]
        dx[chain, 1 - a] = d.offsets[r]
        d_ends[r, :, a] = np.outer([-1.0, 1.0], d.half_lengths[r])
        d_ends[r, :, 1 - a] = d.offsets[r]
    e = rest[network.edges[:, 1]] - rest[network.edges[:, 0]]
    tangent = e / network.rest_lengths[:, None]
    d_length = np.einsum("ec,ecg->eg", tangent, dx[network.edges[:, 1]] - dx[network.edges[:, 0]])
    d_voronoi = 0.5 * (
        d_length[network.stencil_edges[:, 0]] + d_length[network.stencil_edges[:, 1]]
    )
    d_final = np.zeros((len(network.fixed_nodes), 3, n_genes))
    d_final[:, :2] = d.final_ends.reshape(-1, 2, n_genes)  # ends in rod order, - then +
    return RestDerivatives(dx, d_length, d_voronoi, d_final, d_ends)


def _element_columns(n_dofs: int, dofs: np.ndarray, values: np.ndarray) -> csr_matrix:
    """(n_dofs x k) matrix whose column e holds element e's values ``values[e]`` at its global
    DOFs ``dofs[e]`` (both (k, d))."""
    k, d = dofs.shape
    return csr_matrix(
        (values.ravel(), (dofs.ravel(), np.repeat(np.arange(k), d))), shape=(n_dofs, k)
    )


def gradient_rest_derivatives(
    model: CentrelineModel, q: np.ndarray
) -> tuple[csr_matrix, csr_matrix]:
    """d(gradient)/d(rest lengths) (n_dofs x edges) and d(gradient)/d(rest Voronoi lengths)
    (n_dofs x stencils) of ``model``'s energy at ``q``, in N/m. Spring joints (zero rest length)
    do not depend on the rest geometry."""
    net, x = model.network, model.positions(q)
    d_stretch = stretch_rest_length_derivatives(x, net.edges, net.rest_lengths, model.EA)
    d_bend = bend_voronoi_derivatives(x, net.stencils, net.voronoi_lengths, model.EI)
    return (
        _element_columns(model.n_dofs, node_dofs(net.edges), d_stretch),
        _element_columns(model.n_dofs, node_dofs(net.stencils), d_bend),
    )


def _first_order_steps(slack: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """(events, G) gene changes |slack| / |rate| that bring each slack to zero (inf if never)."""
    with np.errstate(divide="ignore", invalid="ignore"):  # the masked 0 / 0 of np.where
        return np.where(rate != 0.0, np.abs(slack)[:, None] / np.abs(rate), np.inf)


def _crossing_events(d: LayoutDerivatives):
    """Slacks of the crossing conditions L_x - |x_k| and L_y - |y_j| (m), their derivatives
    and names; a crossing that exists is lost when its smaller slack reaches zero, a missing
    one appears when its only negative slack does."""
    rods = d.layout.rods
    x_rods = [i for i, r in enumerate(rods) if r.axis == 0]
    y_rods = [i for i, r in enumerate(rods) if r.axis == 1]
    slacks, rates, names = [], [], []
    for j in x_rods:
        for k in y_rods:
            pair = ((j, k), (k, j))  # (rod whose half length, rod whose offset)
            s = np.array([rods[h].half_length - abs(rods[o].offset) for h, o in pair])
            if np.all(s < 0):
                continue  # two conditions would have to change
            pick = int(np.argmin(s)) if np.all(s >= 0) else int(np.flatnonzero(s < 0)[0])
            h, o = pair[pick]
            slacks.append(s[pick])
            rates.append(d.half_lengths[h] - np.sign(rods[o].offset) * d.offsets[o])
            verb = "stop" if s[pick] >= 0 else "start"
            names.append(f"rods {rods[j].label} and {rods[k].label} {verb} crossing")
    return slacks, rates, names


def _stub_thresholds(rho: float, min_end_fraction: float, crossed: bool):
    """The stub lengths (in nominal edges) next below and above ``rho`` where the network
    changes, with what changes: a stub below ``min_end_fraction`` is merged into its crossing,
    one of ``rho`` edges gets ``ceil(rho)`` of them."""
    if crossed and rho < min_end_fraction:
        return [(min_end_fraction, "separates from its crossing")]
    count = max(1, int(np.ceil(rho - 1e-9)))
    out = [(float(count), f"{count} -> {count + 1} edges")]
    if count > 1:
        out.append((count - 1.0, f"{count} -> {count - 1} edges"))
    elif crossed:
        out.append((min_end_fraction, "merges into its crossing"))
    return out


def _stub_events(d: LayoutDerivatives, nodes_per_cell: int, min_end_fraction: float):
    """Stub lengths rho (in nominal edges) of every rod end past its last crossing, measured
    from the nearest event (merge threshold or a whole number of edges), their derivatives and
    names."""
    layout = d.layout
    rods = layout.rods
    slacks, rates, names = [], [], []
    for r, rod in enumerate(rods):
        cell_axis = 1 if rod.axis == 0 else 0  # x-rods cross y-rods, spaced d_y apart
        edge = layout.spacing[cell_axis] / nodes_per_cell
        d_edge = d.spacing[cell_axis] / nodes_per_cell
        others = [o for pair in layout.crossings for o in pair if r in pair and o != r]
        for side, sign in ((0, -1.0), (1, 1.0)):
            if others:
                o = max(others, key=lambda i: sign * rods[i].offset)  # crossing nearest the end
                gap = rod.half_length - sign * rods[o].offset
                d_gap = d.half_lengths[r] - sign * d.offsets[o]
            elif side == 0:
                gap, d_gap = 2.0 * rod.half_length, 2.0 * d.half_lengths[r]
            else:
                continue
            rho = gap / edge
            d_rho = (d_gap - rho * d_edge) / edge
            end = (
                f"rod {rod.label} end at {'-+'[side]}{'xy'[rod.axis]} "
                f"({rho:.6g} edges past its last crossing):"
            )
            for value, what in _stub_thresholds(rho, min_end_fraction, bool(others)):
                slacks.append(rho - value)
                rates.append(d_rho)
                names.append(f"{end} {what}")
    return slacks, rates, names


def _check_resolution(
    network: RodNetwork, nodes_per_cell: int, min_end_fraction: float, merged: int
) -> None:
    """ValueError unless ``network`` has ``nodes_per_cell`` edges between adjacent crossings
    and the ``merged`` merged ends that ``min_end_fraction`` gives."""
    is_crossing = np.zeros(network.n_nodes, dtype=bool)
    is_crossing[network.crossing_nodes] = True
    cells = np.concatenate([np.diff(np.flatnonzero(is_crossing[c])) for c in network.rods])
    if np.any(cells != nodes_per_cell) or len(network.merged_ends) != merged:
        raise ValueError(
            f"the network was not built with nodes_per_cell={nodes_per_cell} and "
            f"min_end_fraction={min_end_fraction:g} (cells of {sorted(set(cells.tolist()))} "
            f"edges, {len(network.merged_ends)} merged ends instead of {merged})"
        )


def topology_margins(
    network: RodNetwork, d: LayoutDerivatives, nodes_per_cell: int, min_end_fraction: float
) -> TopologyMargins:
    """Per gene, the first-order distance to the nearest topology change of ``network``, built
    by ``gridshell_network(d.layout, nodes_per_cell, min_end_fraction)`` (see module; a
    ValueError when it was built otherwise)."""
    n_genes = len(d.gene_names)
    slacks, rates, names = [], [], []
    for found in (_crossing_events(d), _stub_events(d, nodes_per_cell, min_end_fraction)):
        slacks += found[0]
        rates += found[1]
        names += found[2]
    merged = sum(name.endswith("separates from its crossing") for name in names)
    _check_resolution(network, nodes_per_cell, min_end_fraction, merged)
    if not slacks:
        return TopologyMargins(np.full(n_genes, np.inf), ("none",) * n_genes)
    steps = _first_order_steps(np.array(slacks), np.array(rates).reshape(len(slacks), n_genes))
    nearest = np.argmin(steps, axis=0)
    margins = steps[nearest, np.arange(n_genes)]
    events = tuple(
        names[k] if np.isfinite(m) else "none" for k, m in zip(nearest, margins, strict=True)
    )
    return TopologyMargins(margins, events)

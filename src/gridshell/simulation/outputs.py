"""Design outputs of an equilibrium and their exact derivatives with respect to the genes.

From an :class:`~gridshell.simulation.sensitivity.EquilibriumSensitivity` (dx/dp of every
node): eq. (22) over the nodes and over the stations (:mod:`gridshell.mechanics.stations`), KS
aggregates of the axial strains (the strain limit) and of the stations' distances to the target
(rod loops, :data:`~gridshell.simulation.shape_fit.LOOP_DISTANCE_REL`), the lowest free node
(GC7) and every node's height: what a constrained local search at the reference resolution
needs (:mod:`gridshell.optimize.certify`). The kinks of these outputs are in
:class:`OutputGradients`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from gridshell.mechanics.prolongation import natural_splines
from gridshell.mechanics.stations import rod_knots, rod_lengths, rod_stations
from gridshell.simulation.sensitivity import EquilibriumSensitivity
from gridshell.simulation.shape_fit import LOOP_DISTANCE_REL

if TYPE_CHECKING:
    from gridshell.surfaces import Target

STRAIN_KS_RHO = 2e4
"""Default weight rho of the KS aggregate of the axial strains (see :func:`strain_ks`)."""

LOOP_KS_RHO = 400.0
"""Weight rho of the KS aggregate of the station distances in units of the rod-loop bound
(``LOOP_DISTANCE_REL`` R_eq): at most log(stations) / rho above the largest, about 2 % of the
bound for 3000 stations."""


def ks_max(values: np.ndarray, rho: float) -> tuple[float, np.ndarray]:
    """Kreisselmeier-Steinhauser aggregate KS = v_max + log(sum_k exp(rho (v_k - v_max))) / rho
    of ``values`` (m,) and its derivative with respect to them (the softmax weights).

    Smooth, and a tight upper bound of the largest value:
    max v <= KS <= max v + log(m) / rho."""
    if not rho > 0:
        raise ValueError(f"the KS weight rho must be > 0, got {rho!r}")
    top = float(values.max())
    w = np.exp(rho * (values - top))
    total = float(w.sum())
    return top + np.log(total) / rho, w / total


def strain_ks(strain: np.ndarray, rho: float = STRAIN_KS_RHO) -> tuple[float, np.ndarray]:
    """KS aggregate (:func:`ks_max`) of |strain| over s = (strain, -strain) and its derivative
    with respect to the strains.

    Smooth everywhere (also where a strain changes sign) and bounds the largest strain:
    max |strain| <= KS <= max |strain| + log(2 m) / rho for m strains (with the default rho and
    2000 edges, at most 4e-4 above it)."""
    value, w = ks_max(np.concatenate([strain, -strain]), rho)
    m = len(strain)
    return value, w[:m] - w[m:]


STATION_STEP = 1e-6
"""Step (gene units) of the central difference that moves the stations' spline knots and arcs
along their exact derivatives (see :func:`station_derivatives`)."""


def station_derivatives(sensitivity: EquilibriumSensitivity):
    """The network's stations (:mod:`gridshell.mechanics.stations`) on the equilibrium:
    ``(stations, positions (S, 3), d positions (S, 3, G), d weights (S, G))``, m per gene unit.

    A station is the natural cubic spline through its rod's nodes in rest arc length, at a fixed
    fraction of the rod's rest length, weighted by a fixed share of it. Its derivative is the
    spline of the nodes' derivatives (the spline is linear in its values) plus the move of the
    knots and of the station along the rest geometry's exact derivatives, at fixed node
    positions; that part, a smooth function of the knots and the arc (C2 where a station crosses
    a knot), is a central difference with step ``STATION_STEP`` (error near 1e-10). All
    splines go through one banded solve.
    """
    s, net = sensitivity, sensitivity.network
    n_genes = len(s.gene_names)
    stations = rod_stations(net)
    lengths = rod_lengths(net)
    ends, d_ends = net.rod_rest_ends, s.rest.rod_rest_ends
    direction = (ends[:, 1] - ends[:, 0]) / lengths[:, None]
    d_lengths = np.einsum("rc,rcg->rg", direction, d_ends[:, 1] - d_ends[:, 0])[stations.rod]
    d_arc = (stations.arc / lengths[stations.rod])[:, None] * d_lengths
    d_weights = (stations.weights / lengths[stations.rod])[:, None] * d_lengths
    per_rod = [stations.rod == r for r in range(len(net.rods))]
    knots, values, at = rod_knots(net), [s.positions[rod] for rod in net.rods], []
    columns = [  # positions and their derivatives for all genes, as columns of one spline
        np.hstack([s.positions[rod], s.dx_dp[rod].reshape(len(rod), -1)]) for rod in net.rods
    ]
    both = natural_splines(knots, columns, [stations.arc[m] for m in per_rod])
    positions, d_at = both[:, :3], both[:, 3:].reshape(-1, 3, n_genes)
    moved_knots = []
    for i in range(n_genes):
        for t in (STATION_STEP, -STATION_STEP):
            shifted = replace(
                net,
                rest_positions=net.rest_positions + t * s.rest.positions[..., i],
                rod_rest_ends=ends + t * d_ends[..., i],
            )
            moved_knots += rod_knots(shifted)
            at += [(stations.arc + t * d_arc[:, i])[m] for m in per_rod]
    moved = natural_splines(moved_knots, values * (2 * n_genes), at)
    moved = moved.reshape(n_genes, 2, len(stations), 3)
    d_at += np.moveaxis(moved[:, 0] - moved[:, 1], 0, -1) / (2.0 * STATION_STEP)
    return stations, positions, d_at, d_weights


def _mean_residual(target: Target, at, d_at, weights, d_weights, moving):
    """Weighted mean of |Γ| over points ``at`` (P, 3) and its derivative (G,), from the
    points' derivatives (P, 3, G) and the weights' (P,) and theirs (P, G); with the first-order
    gene step (G,) at which one of the ``moving`` points' residual changes sign (a kink)."""
    gamma = target.residual(at)
    d_gamma = np.einsum("pc,pcg->pg", target.residual_gradient(at), d_at)
    total = float(weights.sum())
    value = float(weights @ np.abs(gamma)) / total
    d_value = (np.abs(gamma) @ d_weights + (weights * np.sign(gamma)) @ d_gamma) / total
    d_value -= value * d_weights.sum(axis=0) / total
    with np.errstate(divide="ignore", invalid="ignore"):
        kink = np.abs(gamma[moving])[:, None] / np.abs(d_gamma[moving])
    return value, d_value, np.nan_to_num(kink, nan=np.inf).min(axis=0, initial=np.inf)


@dataclass(frozen=True)
class OutputGradients:
    """Outputs of an equilibrium and their derivatives with respect to the genes (G,).

    ``fitness``: eq. (22) over the nodes (R_eq as in the text); ``fitness_margin`` (G,): the
    first-order gene step at which a free node's residual changes sign, a kink of eq. (22).
    ``station_fitness`` and ``station_margin``: the same over the stations (the rest-length
    mean of :mod:`gridshell.mechanics.stations`; its kinks where a station's residual changes
    sign).
    ``strain_ks`` with weight ``ks_rho``: the smooth aggregate of :func:`strain_ks`, next to the
    exact ``max_strain``. ``z_min``: height of the lowest free node (GC7; prescribed ends stay
    at z = 0), differentiable where no other node that is not its mirror image ties with it.
    ``d_heights`` (N, G): every node's height.
    ``loop_ks``: the KS aggregate (weight ``LOOP_KS_RHO``) of the stations' distances to the
    target in units of the rod-loop bound ``LOOP_DISTANCE_REL`` R_eq (a rod loops where the
    largest exceeds 1; ``loop_ks`` >= it), from each distance's derivative, the unit vector from
    the station's closest point on the target (exact wherever the closest point is unique).
    """

    fitness: float
    d_fitness: np.ndarray
    fitness_margin: np.ndarray
    station_fitness: float
    d_station_fitness: np.ndarray
    station_margin: np.ndarray
    max_strain: float
    strain_ks: float
    d_strain_ks: np.ndarray
    ks_rho: float
    z_min: float
    d_z_min: np.ndarray
    d_heights: np.ndarray
    loop_ks: float
    d_loop_ks: np.ndarray


def _loop_ks(target: Target, at: np.ndarray, d_at: np.ndarray) -> tuple[float, np.ndarray]:
    """KS aggregate of the distances of stations ``at`` (S, 3) to ``target`` over the rod-loop
    bound, and its derivative (G,) from the stations' derivatives ``d_at`` (S, 3, G)."""
    bound = LOOP_DISTANCE_REL * float(target.equivalent_radius("text"))
    closest, distance = target.closest_points(at)
    with np.errstate(divide="ignore", invalid="ignore"):
        away = np.where(distance[:, None] > 0.0, (at - closest) / distance[:, None], 0.0)
    value, weights = ks_max(distance / bound, LOOP_KS_RHO)
    return value, np.einsum("s,sc,scg->g", weights, away, d_at) / bound


def output_gradients(
    sensitivity: EquilibriumSensitivity, target: Target, ks_rho: float = STRAIN_KS_RHO
) -> OutputGradients:
    """Eq. (22) over the nodes and over the stations, the KS aggregates of the strains and of the
    station distances (rod loops), the lowest free node and all node heights, with their
    derivatives with respect to the genes (see :class:`OutputGradients`)."""
    s, x, net = sensitivity, sensitivity.positions, sensitivity.network
    radius = target.equivalent_radius("text")
    free = np.zeros(len(x), dtype=bool)
    free[net.free_nodes] = True
    ones = np.ones(len(x))
    fitness, d_fitness, kinks = _mean_residual(
        target, x, s.dx_dp, ones, np.zeros_like(s.dx_dp[:, 0]), free
    )
    stations, at, d_at, d_weights = station_derivatives(s)
    inner = (stations.arc > 0.0) & (stations.arc < rod_lengths(net)[stations.rod])
    station_fitness, d_station, station_kinks = _mean_residual(
        target, at, d_at, stations.weights, d_weights, inner
    )
    loop_ks, d_loop_ks = _loop_ks(target, at, d_at)
    strain = np.linalg.norm(x[net.edges[:, 1]] - x[net.edges[:, 0]], axis=1) / net.rest_lengths
    ks, weights = strain_ks(strain - 1.0, ks_rho)
    lowest = net.free_nodes[int(np.argmin(x[net.free_nodes, 2]))]
    return OutputGradients(
        fitness=fitness / radius,
        d_fitness=d_fitness / radius,
        fitness_margin=kinks,
        station_fitness=station_fitness / radius,
        d_station_fitness=d_station / radius,
        station_margin=station_kinks,
        max_strain=float(np.abs(strain - 1.0).max()),
        strain_ks=ks,
        d_strain_ks=weights @ s.strain_derivatives(),
        ks_rho=float(ks_rho),
        z_min=float(x[lowest, 2]),
        d_z_min=s.dx_dp[lowest, 2].copy(),
        d_heights=s.dx_dp[:, 2].copy(),
        loop_ks=loop_ks,
        d_loop_ks=d_loop_ks,
    )

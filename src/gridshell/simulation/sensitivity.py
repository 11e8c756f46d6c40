"""Exact sensitivities of a converged static equilibrium with respect to the genes.

At an equilibrium the free-DOF gradient of the energy vanishes, g(q_f, q_d, L, V) = 0, with q_f
the free DOFs, q_d the prescribed ones (the rod ends on the final boundary), L the rest lengths
and V the rest Voronoi lengths: the centreline energy depends on the rest positions only through
L and V. The genes p move all three of q_d, L, V, so by the implicit function theorem

    H_ff dq_f/dp = -(H_fd dq_d/dp + dg_f/dL dL/dp + dg_f/dV dV/dp),

one linear solve per gene with one factorisation of the final Hessian H_ff (the direct method;
with a handful of genes it costs what one adjoint solve per output would). The mixed
derivatives dg/dL, dg/dV are analytic kernels beside the energies
(:func:`~gridshell.mechanics.network_derivatives.gradient_rest_derivatives`); the map from genes
to L, V and q_d is exact for a fixed network topology
(:mod:`gridshell.mechanics.network_derivatives`) on top of a fourth-order difference of the
closed-form layout (:mod:`gridshell.design.layout_derivatives`, exact to about 1e-11). No
equilibrium is differenced. The full model is not covered: its reference frames depend on the
loading path.

Outputs (:func:`output_gradients`): eq. (22) over the nodes and over the stations, a KS
aggregate of the axial strains, the lowest node (GC7) and every node's height; any function of
the node positions through :meth:`EquilibriumSensitivity.gradient`.

The genes keep the design's mirror symmetry, so when the equilibrium has mirror symmetries the
solve runs on the unknowns of those symmetries (the same reduction the static solver uses; the
solution equals the one over all free DOFs whenever H_ff is non-singular), else on all free DOFs.

Where the map is not differentiable: the network's topology changes (a rod end's stub crosses
the merge threshold or a whole number of edges, two rods start or stop crossing).
:attr:`EquilibriumSensitivity.topology` gives per gene the first-order step to the nearest such
change and names it; a layout whose crossings change within the stencil raises
:class:`~gridshell.design.layout_derivatives.TopologyChangeError`. The outputs have kinks of
their own: eq. (22) where a node's (a station's) residual changes sign
(:attr:`OutputGradients.fitness_margin`, ``station_margin``: the step to the nearest), the lowest
node where two nodes that are not mirror images tie.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from gridshell.design.layout_derivatives import STEP, layout_derivatives
from gridshell.mechanics.network import RodNetwork
from gridshell.mechanics.network_derivatives import (
    RestDerivatives,
    TopologyMargins,
    gradient_rest_derivatives,
    rest_derivatives,
    topology_margins,
)
from gridshell.mechanics.prolongation import natural_splines
from gridshell.mechanics.stations import rod_knots, rod_lengths, rod_stations
from gridshell.mechanics.symmetry import symmetric_dofmap, symmetry_group
from gridshell.simulation.settings import SimulationSettings
from gridshell.simulation.simulate import (
    SimulationResult,
    build_model,
    choose_model,
    spring_joints,
)
from gridshell.solvers.linalg import factor_symmetric, solve_pivoted

if TYPE_CHECKING:
    from gridshell.design.design import Design
    from gridshell.surfaces import Target

STRAIN_KS_RHO = 2e4
"""Default weight rho of the KS aggregate of the axial strains (see :func:`strain_ks`)."""

RESIDUAL_FACTOR = 10.0
"""An equilibrium's largest free force may exceed the result's Newton tolerance by this factor."""


@dataclass(frozen=True)
class EquilibriumSensitivity:
    """Derivatives of an equilibrium with respect to the genes (last axis, ``gene_names``).

    ``dx_dp`` (N, 3, G): node positions, m per gene unit (m or rad), prescribed ends included;
    ``rest``: the rest geometry's derivatives; ``topology``: per gene the first-order step to the
    nearest topology change of the network, beyond which these derivatives say nothing;
    ``unknowns``: the system solved, in words; ``definite``: whether its Hessian was positive
    definite (if not, the equilibrium is unstable and was solved by pivoted LU).
    """

    gene_names: tuple[str, ...]
    network: RodNetwork
    positions: np.ndarray
    dx_dp: np.ndarray
    rest: RestDerivatives
    topology: TopologyMargins
    unknowns: str
    definite: bool

    @property
    def dq_dp(self) -> np.ndarray:
        """(n_dofs, G): the same derivatives over the DOF vector (3 per node)."""
        return self.dx_dp.reshape(-1, len(self.gene_names))

    def gradient(self, d_dx: np.ndarray | Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
        """dJ/dp (G,) of a function J of the node positions, from its gradient dJ/dx (N, 3) or
        a callable returning it at the equilibrium positions (N, 3), m."""
        grad = d_dx(self.positions) if callable(d_dx) else d_dx
        grad = np.asarray(grad, dtype=float)
        if grad.shape != self.positions.shape:
            raise ValueError(
                f"dJ/dx must have the positions' shape {self.positions.shape}, got {grad.shape}"
            )
        return np.einsum("nc,ncg->g", grad, self.dx_dp)

    def strain_derivatives(self) -> np.ndarray:
        """d(axial strain)/dp (m edges, G) of every edge, strain = l / L - 1."""
        net, x = self.network, self.positions
        e = x[net.edges[:, 1]] - x[net.edges[:, 0]]
        length = np.linalg.norm(e, axis=1)
        de = self.dx_dp[net.edges[:, 1]] - self.dx_dp[net.edges[:, 0]]
        dl = np.einsum("ec,ecg->eg", e / length[:, None], de)
        rest = net.rest_lengths[:, None]
        return dl / rest - length[:, None] * self.rest.rest_lengths / rest**2


def _check_result(design: Design, settings: SimulationSettings, result: SimulationResult) -> str:
    """The model name, after checking that ``result`` is a converged solve with a model whose
    sensitivities this module knows (that its network is the one ``design`` and ``settings``
    build is checked with the rest derivatives)."""
    if not result.converged:
        raise ValueError(f"no sensitivities of a solve that did not converge ({result.reason})")
    name, _ = choose_model(settings.model, settings.section)
    if name != "centreline":
        raise ValueError(
            f"sensitivities need the centreline model (model {settings.model!r} resolves to "
            f"{name!r}, whose reference frames depend on the loading path)"
        )
    if settings.joint == "spring-explicit":
        raise ValueError(
            "sensitivities need the springs in the equilibrium: joint 'spring-explicit' lags "
            "them by a time step; use 'shared' or 'spring-implicit'"
        )
    return name


def _symmetries_of(network: RodNetwork, x: np.ndarray, tol: float = 1e-9):
    """The network's mirrors that also leave the configuration ``x`` (N, 3) unchanged."""
    scale = max(1.0, float(np.abs(x).max()))
    return [
        (g, perm)
        for g, perm in symmetry_group(network)
        if np.abs(x @ g.T - x[perm]).max() <= tol * scale
    ]


def equilibrium_sensitivity(
    design: Design,
    settings: SimulationSettings,
    result: SimulationResult,
    step: float = STEP,
    reduce: bool = True,
) -> EquilibriumSensitivity:
    """Derivatives of ``result``'s equilibrium with respect to ``design``'s genes.

    Parameters
    ----------
    design, settings
        What ``result`` solved (the same network is rebuilt and compared).
    result : SimulationResult
        A converged solve (static or dynamic) with the centreline model and shared or implicit
        spring joints.
    step : float
        Stencil step of the layout's derivatives (m or rad, see
        :mod:`gridshell.design.layout_derivatives`).
    reduce : bool
        Solve on the unknowns of the equilibrium's mirror symmetries (shared joints only).

    Raises
    ------
    ValueError
        For a result that is not such an equilibrium of this design and these settings.
    gridshell.design.layout_derivatives.TopologyChangeError
        When the set of rod crossings changes within ``2 * step`` of some gene.
    """
    name = _check_result(design, settings, result)
    network = result.network
    d_layout = layout_derivatives(design, step)
    rest = rest_derivatives(network, d_layout)
    topology = topology_margins(
        network, d_layout, settings.nodes_per_cell, settings.min_end_fraction
    )
    joints = spring_joints(network, settings) if settings.joint == "spring-implicit" else None
    model = build_model(name, network, settings.section, joints)
    q = result.positions.ravel().copy()
    group = _symmetries_of(network, result.positions) if reduce and joints is None else []
    if len(group) > 1:
        model.use_dofmap(symmetric_dofmap(network, model.free, group))
    _, grad, blocks = model.evaluate(q, True)
    residual = float(np.abs(grad[model.free]).max(initial=0.0))
    if residual > RESIDUAL_FACTOR * max(result.force_tol, result.residual):
        raise ValueError(
            f"not an equilibrium: largest free force {residual:.3g} N, above "
            f"{RESIDUAL_FACTOR:g} x the solve's tolerance {result.force_tol:.3g} N"
        )
    n_genes = len(d_layout.gene_names)
    moved_ends = np.zeros((model.n_dofs, n_genes))
    moved_ends[model.fixed] = rest.fixed_final.reshape(-1, n_genes)
    d_length, d_voronoi = gradient_rest_derivatives(model, q)
    load = d_length @ rest.rest_lengths + d_voronoi @ rest.voronoi_lengths
    dofs = model.dofs
    rhs = np.stack(
        [
            dofs.reduce(load[:, i]) + model.assembler.product(blocks, moved_ends[:, i])
            for i in range(n_genes)
        ],
        axis=1,
    )
    hessian = model.assembler.system(blocks)
    factor, definite = factor_symmetric(hessian)
    if definite:
        solution = factor.solve(-rhs)
    else:
        columns = [solve_pivoted(hessian, -rhs[:, i]) for i in range(n_genes)]
        if any(c is None for c in columns):
            raise ValueError("the equilibrium's Hessian is singular: no sensitivities there")
        solution = np.stack(columns, axis=1)
    dq = np.stack([dofs.expand(solution[:, i], moved_ends[:, i]) for i in range(n_genes)], 1)
    return EquilibriumSensitivity(
        gene_names=d_layout.gene_names,
        network=network,
        positions=result.positions.copy(),
        dx_dp=dq.reshape(network.n_nodes, 3, n_genes),
        rest=rest,
        topology=topology,
        unknowns=dofs.description if len(group) > 1 else f"all {len(model.free)} free DOFs",
        definite=definite,
    )


def strain_ks(strain: np.ndarray, rho: float = STRAIN_KS_RHO) -> tuple[float, np.ndarray]:
    """Kreisselmeier-Steinhauser aggregate of |strain| and its derivative with respect to the
    strains: KS = s_max + log(sum_k exp(rho (s_k - s_max))) / rho over s = (strain, -strain).

    Smooth everywhere (also where a strain changes sign) and bounds the largest strain:
    max |strain| <= KS <= max |strain| + log(2 m) / rho for m strains (with the default rho and
    2000 edges, at most 4e-4 above it)."""
    if not rho > 0:
        raise ValueError(f"the KS weight rho must be > 0, got {rho!r}")
    s = np.concatenate([strain, -strain])
    top = float(s.max())
    w = np.exp(rho * (s - top))
    total = float(w.sum())
    w /= total
    m = len(strain)
    return top + np.log(total) / rho, w[:m] - w[m:]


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


def output_gradients(
    sensitivity: EquilibriumSensitivity, target: Target, ks_rho: float = STRAIN_KS_RHO
) -> OutputGradients:
    """Eq. (22) over the nodes and over the stations, the KS aggregate of the strains, the lowest
    free node and all node heights, with their derivatives with respect to the genes (see
    :class:`OutputGradients`)."""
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
    )

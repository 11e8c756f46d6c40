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

Outputs: any function of the node positions through :meth:`EquilibriumSensitivity.gradient`;
the design outputs (eq. (22), strain and rod-loop aggregates, GC7) in
:mod:`gridshell.simulation.outputs`.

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
from dataclasses import dataclass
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

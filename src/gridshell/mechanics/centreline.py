"""Elastic energy of a rod network as a function of its DOF vector (DER, eqs. 5-13).

Two models share one interface (:class:`gridshell.solvers.RodModel`; the shared parts are in
:mod:`gridshell.mechanics.base`):

- :class:`CentrelineModel`: positions only. Exact for the equilibria of isotropic, naturally
  straight rods whose joints and ends carry no moment: their equilibrium twist is zero, the
  material frames are then parallel-transported and the bending energy reduces to
  ``1/2 EI |kappa b|² / l``. No frames, no twist DOFs.
- :class:`~gridshell.mechanics.full.FullModel`: positions plus one twist angle per edge,
  reference frames carried by time-parallel transport between steps and the reference twist
  updated incrementally; needed for anisotropic sections (or natural twist), and used to prove
  the centreline reduction.

Both take optional :class:`~gridshell.mechanics.joints.SpringJoints` (the spring methods of
section 3.2): their energy, gradient and Hessian then join the elastic ones (implicit springs).

DOF vector: node positions ``x`` (3 per node, m) first, then (full model) twist angles (rad).
Energies in J, gradients in N (or N m for twist DOFs), Hessians accordingly.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from gridshell.mechanics.base import NetworkModel
from gridshell.mechanics.energies.bending import bend_batch
from gridshell.mechanics.energies.stretching import stretch_batch
from gridshell.mechanics.joints import SpringJoints
from gridshell.mechanics.network import RodNetwork
from gridshell.mechanics.orbits import MirrorOrbits, mirror_orbits
from gridshell.mechanics.section import Section
from gridshell.mechanics.stresses import curvature_binormals
from gridshell.solvers.assembly import add_family
from gridshell.solvers.dofmap import DofMap, node_dofs


@njit(cache=True)
def _stretch_and_bend(x, stretch, bend, stretch_dofs, bend_dofs, n_dofs, want_hessian):
    """Energy (J), gradient over ``n_dofs`` DOFs (N) and element Hessian blocks (N/m; shape
    (0, d, d) without ``want_hessian``) of stretching at the edges ``stretch`` (edges, rest
    lengths, EA) and bending at the stencils ``bend`` (triplets, Voronoi lengths, EI), for node
    positions ``x`` (N, 3) in m; ``stretch_dofs``, ``bend_dofs`` are the elements' global DOFs.
    One compiled call for what a Newton evaluation needs."""
    e_s, g_s, h_s = stretch_batch(x, stretch[0], stretch[1], stretch[2], want_hessian)
    e_b, g_b, h_b = bend_batch(x, bend[0], bend[1], bend[2], want_hessian)
    grad = np.zeros(n_dofs)
    add_family(grad, stretch_dofs, g_s)
    add_family(grad, bend_dofs, g_b)
    return e_s + e_b, grad, h_s, h_b


class CentrelineModel(NetworkModel):
    """Stretching + isotropic bending on node positions only (see module docstring)."""

    name = "centreline"

    def __init__(self, network: RodNetwork, section: Section, springs: SpringJoints | None = None):
        if not section.isotropic:
            raise ValueError(
                "the centreline model needs an isotropic (circular) section; "
                "use the full model for anisotropic sections"
            )
        super().__init__(network, section, 3 * network.n_nodes, springs)
        self.EI = np.full(len(network.stencils), section.EI[0])
        self._stretch_dofs = node_dofs(network.edges)
        self._bend_dofs = node_dofs(network.stencils)
        self.assembler = self.build_assembler([self._stretch_dofs, self._bend_dofs])
        self._orbits: MirrorOrbits | None = None  # of the current mirror reduction

    def use_dofmap(self, dofmap: DofMap) -> None:
        """As :meth:`NetworkModel.use_dofmap`; on a mirror reduction the solvers then evaluate
        one element per mirror orbit (:mod:`gridshell.mechanics.orbits`)."""
        super().use_dofmap(dofmap)
        orbits = mirror_orbits(self.network, dofmap, self.n_dofs) if self.springs is None else None
        self._orbits = orbits
        if orbits is not None:  # the representatives' data, gathered once
            net, edges, stencils = self.network, orbits.edges, orbits.stencils
            self._orbit_stretch = (
                net.edges[edges],
                net.rest_lengths[edges],
                self.EA[edges] * orbits.edge_weights,
            )
            self._orbit_bend = (
                net.stencils[stencils],
                net.voronoi_lengths[stencils],
                self.EI[stencils] * orbits.stencil_weights,
            )

    def solver_evaluate(self, q: np.ndarray, want_hessian: bool = True):
        """Energy (J), gradient (N) and Hessian blocks for the solvers' unknowns, with the
        assembler of the blocks: on a mirror reduction and a state its mirrors keep, of one
        element per orbit with its stiffness times the orbit size (the gradient is then right
        on the unknowns only: its mirror images are left out); else :meth:`evaluate`."""
        orbits = self._orbits
        if orbits is None or not orbits.holds(q):
            return (*self.evaluate(q, want_hessian), self.assembler)
        energy, grad, h_s, h_b = _stretch_and_bend(
            self.positions(q),
            self._orbit_stretch,
            self._orbit_bend,
            *orbits.element_dofs,
            self.n_dofs,
            want_hessian,
        )
        return energy, grad, [h_s, h_b] if want_hessian else None, orbits.assembler

    def energies(self, q: np.ndarray) -> dict[str, float]:
        """Elastic energy split (J): stretch, bend, twist (zero in this model)."""
        x = self.positions(q)
        net = self.network
        e_s = stretch_batch(x, net.edges, net.rest_lengths, self.EA, False)[0]
        e_b = bend_batch(x, net.stencils, net.voronoi_lengths, self.EI, False)[0]
        return {"stretch": float(e_s), "bend": float(e_b), "twist": 0.0}

    def evaluate(self, q: np.ndarray, want_hessian: bool = True):
        """Elastic (+ spring) energy (J), full gradient (N) and element Hessian blocks (or None)."""
        net = self.network
        energy, grad, h_s, h_b = _stretch_and_bend(
            self.positions(q),
            (net.edges, net.rest_lengths, self.EA),
            (net.stencils, net.voronoi_lengths, self.EI),
            self._stretch_dofs,
            self._bend_dofs,
            self.n_dofs,
            want_hessian,
        )
        return self.add_springs(q, energy, grad, [h_s, h_b] if want_hessian else None, want_hessian)

    def curvatures(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Curvature (s, 2) in 1/m and twist rate (s,) in rad/m per stencil: |kappa_b| / lv
        (the resultant; a round section has no preferred axis) and zero twist."""
        net = self.network
        kb = curvature_binormals(self.positions(q), net.stencils)
        kappa = np.zeros((len(net.stencils), 2))
        kappa[:, 0] = np.linalg.norm(kb, axis=1) / net.voronoi_lengths
        return kappa, np.zeros(len(net.stencils))

"""Full discrete-elastic-rod model: node positions plus one twist angle per edge.

Reference frames live on the edges. Within a step they are carried from the last committed
state to the current tangents by time-parallel transport, and the reference twist is updated
incrementally from its committed value (no 2 pi jumps); :meth:`FullModel.commit` makes the
current state the new base. Material curvatures use the averaged directors of eq. (7), so
anisotropic sections (ellipses, rectangles) are supported; m1 starts normal to the flat grid,
so kappa1 (stiffness ``Section.EI[0]``) is the out-of-plane bending.

For equal bending stiffnesses (a round or square section) the energy is unchanged when all
twist angles of a rod rotate together (a rigid spin of its material frames), which leaves
the Hessian singular; the twist angle of the first edge of each rod is then held at zero
(``gauge_edges``). The ends carry no moment, so this fixes nothing physical. That gauge is not
mirror invariant (a mirror maps a rod's first edge onto a last one), so only the anisotropic
model has the mirror-symmetry reduction (:mod:`gridshell.mechanics.symmetry`).
"""

from __future__ import annotations

import numpy as np

from gridshell.mechanics.base import NetworkModel
from gridshell.mechanics.energies.frames import (
    edge_tangents,
    initial_frames,
    material_frames,
    reference_twist,
    transport_frames,
)
from gridshell.mechanics.energies.material_bending import material_bend_batch
from gridshell.mechanics.energies.stretching import stretch_batch
from gridshell.mechanics.energies.twisting import twist_batch
from gridshell.mechanics.joints import SpringJoints
from gridshell.mechanics.network import RodNetwork
from gridshell.mechanics.section import Section
from gridshell.mechanics.stresses import curvature_binormals
from gridshell.solvers.assembly import scatter_gradient
from gridshell.solvers.dofmap import node_dofs

UP = np.array([0.0, 0.0, 1.0])  # m1 of the flat rods points up: EI1 bends them out of plane


class FullModel(NetworkModel):
    """Stretching, material-frame bending and twisting with twist DOFs (see module docstring)."""

    name = "full"

    def __init__(self, network: RodNetwork, section: Section, springs: SpringJoints | None = None):
        n_pos = 3 * network.n_nodes
        super().__init__(network, section, n_pos + network.n_edges, springs)
        self.EI1, self.EI2 = section.EI
        self.GJ = section.GJ
        x = network.rest_positions
        self.tangents = edge_tangents(x, network.edges)
        self.a1, self.a2 = initial_frames(x, network.edges, network.stencil_edges, UP)
        s = len(network.stencils)
        self.ref_twist = np.zeros(s)
        self.kappa_bar = np.zeros((s, 2))  # naturally straight
        self.twist_bar = np.zeros(s)  # and untwisted
        self._stretch_dofs = node_dofs(network.edges)
        st = network.stencils
        theta = n_pos + network.stencil_edges
        self._stencil_dofs = np.concatenate(
            [
                node_dofs(st[:, [0]]),
                theta[:, [0]],
                node_dofs(st[:, [1]]),
                theta[:, [1]],
                node_dofs(st[:, [2]]),
            ],
            axis=1,
        )
        first_edges = np.array(
            [np.flatnonzero(network.edge_rod == r)[0] for r in range(len(network.rods))]
        )
        self.gauge_edges = first_edges if self.EI1 == self.EI2 else self.gauge_edges
        self.assembler = self.build_assembler(
            [self._stretch_dofs, self._stencil_dofs, self._stencil_dofs],
            extra_fixed=n_pos + self.gauge_edges,
        )

    def reference_directors(self) -> np.ndarray:
        """The committed reference directors a1 (E, 3)."""
        return self.a1

    def twist_lengths(self) -> np.ndarray:
        return self.network.rest_lengths

    def _frames(self, x: np.ndarray):
        """Frames and reference twist of positions ``x`` relative to the committed state."""
        tangents = edge_tangents(x, self.network.edges)
        a1, a2 = transport_frames(self.a1, self.a2, self.tangents, tangents)
        twist = reference_twist(a1, tangents, self.network.stencil_edges, self.ref_twist)
        return tangents, a1, a2, twist

    def _terms(self, q: np.ndarray, want_hessian: bool):
        net = self.network
        x, theta = self.positions(q), q[self.n_position_dofs :]
        _, a1, a2, twist = self._frames(x)
        stretch = stretch_batch(x, net.edges, net.rest_lengths, self.EA, want_hessian)
        bend = material_bend_batch(
            x,
            theta,
            net.stencils,
            net.stencil_edges,
            a1,
            a2,
            net.voronoi_lengths,
            self.EI1,
            self.EI2,
            self.kappa_bar,
            want_hessian,
        )
        twisting = twist_batch(
            x,
            theta,
            net.stencils,
            net.stencil_edges,
            twist,
            net.voronoi_lengths,
            self.GJ,
            self.twist_bar,
            want_hessian,
        )
        return stretch, bend, twisting

    def energies(self, q: np.ndarray) -> dict[str, float]:
        """Elastic energy split (J): stretch, bend, twist."""
        stretch, bend, twisting = self._terms(q, False)
        return {"stretch": float(stretch[0]), "bend": float(bend[0]), "twist": float(twisting[0])}

    def evaluate(self, q: np.ndarray, want_hessian: bool = True):
        """Elastic (+ spring) energy (J), full gradient and element Hessian blocks (or None)."""
        terms = self._terms(q, want_hessian)
        dofs = [self._stretch_dofs, self._stencil_dofs, self._stencil_dofs]
        grad = scatter_gradient(self.n_dofs, dofs, [t[1] for t in terms])
        energy = sum(t[0] for t in terms)
        return self.add_springs(
            q, energy, grad, [t[2] for t in terms] if want_hessian else None, want_hessian
        )

    def curvatures(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Material curvatures (kappa1, kappa2) (s, 2) in 1/m and twist rates (s,) in rad/m:
        the integrated values of the energies (eqs. 7, 11) over the rest Voronoi length."""
        net = self.network
        x, theta = self.positions(q), q[self.n_position_dofs :]
        _, a1, a2, twist = self._frames(x)
        m1, m2 = material_frames(a1, a2, theta)
        kb = curvature_binormals(x, net.stencils)
        i, j = net.stencil_edges[:, 0], net.stencil_edges[:, 1]
        kappa = np.column_stack(
            [
                0.5 * np.einsum("ij,ij->i", m2[i] + m2[j], kb),
                -0.5 * np.einsum("ij,ij->i", m1[i] + m1[j], kb),
            ]
        )
        return kappa / net.voronoi_lengths[:, None], (theta[j] - theta[i] + twist) / (
            net.voronoi_lengths
        )

    def commit(self, q: np.ndarray) -> None:
        """Make ``q`` the base of frame transport and reference twist."""
        self.tangents, self.a1, self.a2, self.ref_twist = self._frames(self.positions(q))

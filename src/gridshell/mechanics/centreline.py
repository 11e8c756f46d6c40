"""Elastic energy of a rod network as a function of its DOF vector (DER, eqs. 5-13).

Two models share one interface (``evaluate``, ``commit``, masses, prescribed DOFs):

- :class:`CentrelineModel`: positions only. Exact for the equilibria of isotropic, naturally
  straight rods whose joints and ends carry no moment: their equilibrium twist is zero, the
  material frames are then parallel-transported and the bending energy reduces to
  ``1/2 EI |kappa b|² / l``. No frames, no twist DOFs.
- :class:`FullModel`: positions plus one twist angle per edge, reference frames carried by
  time-parallel transport between steps and the reference twist updated incrementally; needed
  for anisotropic sections (or natural twist), and used to prove the centreline reduction.

Both take optional :class:`SpringJoints` (the spring methods of section 3.2): their energy,
gradient and Hessian then join the elastic ones (implicit springs).

DOF vector: node positions ``x`` (3 per node, m) first, then (full model) twist angles (rad).
Energies in J, gradients in N (or N m for twist DOFs), Hessians accordingly.
"""

from __future__ import annotations

import numpy as np

from gridshell.mechanics.energies.bending import bend_batch
from gridshell.mechanics.energies.spring import spring_batch, spring_constants
from gridshell.mechanics.energies.stretching import stretch_batch
from gridshell.mechanics.network import RodNetwork
from gridshell.mechanics.section import Section
from gridshell.solvers.assembly import DofAssembler, scatter_gradient
from gridshell.solvers.dofmap import DofMap


def _node_dofs(nodes: np.ndarray) -> np.ndarray:
    """(k, 3 * len) global position DOFs of node index rows (k, len)."""
    nodes = np.atleast_2d(nodes)
    return (3 * nodes[..., None] + np.arange(3)).reshape(nodes.shape[0], -1)


class SpringJoints:
    """Springs joining the node pairs ``network.spring_pairs``, as one energy term.

    ``k_s`` is the spring constant in N (``c * EI`` for "k_s = c EI", see
    :mod:`gridshell.mechanics.energies.spring`); each pair's stiffness is k_s / 1e-6 m for
    coincident nodes. A model holding it treats the springs implicitly; the dynamic solver can
    instead apply :meth:`force` of the previous step (explicit springs).
    """

    def __init__(self, network: RodNetwork, k_s: float):
        self.pairs = network.spring_pairs
        x = network.rest_positions
        self.stiffness = spring_constants(
            k_s, np.linalg.norm(x[self.pairs[:, 1]] - x[self.pairs[:, 0]], axis=1)
        )
        self.pair_dofs = _node_dofs(self.pairs)
        self._n_position_dofs = 3 * network.n_nodes

    def _positions(self, q: np.ndarray) -> np.ndarray:
        return q[: self._n_position_dofs].reshape(-1, 3)

    def evaluate(self, q: np.ndarray, want_hessian: bool):
        """Spring energy (J), full gradient (N, length of ``q``) and pair Hessians (N/m)."""
        energy, grads, hessians = spring_batch(
            self._positions(q), self.pairs, self.stiffness, want_hessian
        )
        return energy, scatter_gradient(len(q), [self.pair_dofs], [grads]), hessians

    def force(self, q: np.ndarray) -> np.ndarray:
        """Generalised spring force -dE/dq (N) at ``q``."""
        return -self.evaluate(q, False)[1]

    def gaps(self, q: np.ndarray) -> np.ndarray:
        """Distance (m) between the two nodes of each pair."""
        x = self._positions(q)
        return np.linalg.norm(x[self.pairs[:, 1]] - x[self.pairs[:, 0]], axis=1)


class _RodModel:
    """Shared parts: position DOFs, prescribed ends, masses, body forces, spring joints."""

    name = "abstract"

    def __init__(
        self,
        network: RodNetwork,
        section: Section,
        n_dofs: int,
        springs: SpringJoints | None = None,
    ):
        self.network = network
        self.section = section
        self.springs = springs
        self.n_dofs = n_dofs
        self.n_position_dofs = 3 * network.n_nodes
        self.fixed = _node_dofs(network.fixed_nodes[None, :]).ravel()
        self.EA = np.full(network.n_edges, section.EA)

    def _assembler(self, element_dofs: list[np.ndarray], extra_fixed=()) -> DofAssembler:
        free = np.ones(self.n_dofs, dtype=bool)
        free[self.fixed] = False
        free[list(extra_fixed)] = False
        self.free = np.flatnonzero(free)
        if self.springs is not None:
            element_dofs = [*element_dofs, self.springs.pair_dofs]
        self.element_dofs = element_dofs
        self.dofs = DofMap.identity(self.free)
        self._free_assembler = DofAssembler(self.n_dofs, self.dofs, element_dofs)
        return self._free_assembler

    def use_dofmap(self, dofmap: DofMap) -> None:
        """Let solvers work on the unknowns of ``dofmap`` (e.g. a symmetry reduction)."""
        self.dofs = dofmap
        self.assembler = DofAssembler(self.n_dofs, dofmap, self.element_dofs)

    def free_hessian(self, q: np.ndarray):
        """Elastic Hessian over ALL free DOFs at ``q`` (CSC), whatever unknowns the solvers use:
        a stability certificate must see asymmetric modes too."""
        _, _, blocks = self.evaluate(q, True)
        return self._free_assembler.hessian(blocks)

    def _with_springs(
        self, q: np.ndarray, energy: float, grad: np.ndarray, blocks, want_hessian: bool
    ):
        """Add the spring joints (if any) to an evaluation: energy (J), gradient, blocks."""
        if self.springs is None:
            return energy, grad, blocks
        e, g, h = self.springs.evaluate(q, want_hessian)
        return energy + e, grad + g, ([*blocks, h] if want_hessian else None)

    def positions(self, q: np.ndarray) -> np.ndarray:
        """Node positions (N, 3) of DOF vector ``q`` (a view)."""
        return q[: self.n_position_dofs].reshape(-1, 3)

    def with_prescribed(self, q: np.ndarray, fraction: float) -> np.ndarray:
        """Copy of ``q`` with the rod ends moved to ``fraction`` of the actuation."""
        out = q.copy()
        out[self.fixed] = self.network.prescribed_positions(fraction).ravel()
        return out

    def lumped_mass(self) -> np.ndarray:
        """Diagonal mass (kg per position DOF, kg m² per twist DOF): rho A l per node."""
        mass = np.zeros(self.n_dofs)
        node_mass = self.section.density * self.section.area * self.network.node_lengths()
        mass[: self.n_position_dofs] = np.repeat(node_mass, 3)
        mass[self.n_position_dofs :] = self.section.twist_inertia * self._twist_lengths()
        return mass

    def body_force(self, per_length: np.ndarray) -> np.ndarray:
        """Generalised force of a uniform force per unit rod length ``per_length`` (N/m, 3)."""
        force = np.zeros(self.n_dofs)
        force[: self.n_position_dofs] = np.outer(self.network.node_lengths(), per_length).ravel()
        return force

    def axial_strain(self, q: np.ndarray) -> np.ndarray:
        """Axial strain |e| / |e_rest| - 1 of every edge."""
        x = self.positions(q)
        e = x[self.network.edges[:, 1]] - x[self.network.edges[:, 0]]
        return np.linalg.norm(e, axis=1) / self.network.rest_lengths - 1.0

    def commit(self, q: np.ndarray) -> None:
        """Accept ``q`` as the converged state of a step (frames move on in the full model)."""

    def _twist_lengths(self) -> np.ndarray:
        return np.zeros(0)


class CentrelineModel(_RodModel):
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
        self._stretch_dofs = _node_dofs(network.edges)
        self._bend_dofs = _node_dofs(network.stencils)
        self.assembler = self._assembler([self._stretch_dofs, self._bend_dofs])

    def energies(self, q: np.ndarray) -> dict[str, float]:
        """Elastic energy split (J): stretch, bend, twist (zero in this model)."""
        x = self.positions(q)
        net = self.network
        e_s = stretch_batch(x, net.edges, net.rest_lengths, self.EA, False)[0]
        e_b = bend_batch(x, net.stencils, net.voronoi_lengths, self.EI, False)[0]
        return {"stretch": float(e_s), "bend": float(e_b), "twist": 0.0}

    def evaluate(self, q: np.ndarray, want_hessian: bool = True):
        """Elastic (+ spring) energy (J), full gradient (N) and element Hessian blocks (or None)."""
        x = self.positions(q)
        net = self.network
        e_s, g_s, h_s = stretch_batch(x, net.edges, net.rest_lengths, self.EA, want_hessian)
        e_b, g_b, h_b = bend_batch(x, net.stencils, net.voronoi_lengths, self.EI, want_hessian)
        dofs = [self._stretch_dofs, self._bend_dofs]
        grad = scatter_gradient(self.n_dofs, dofs, [g_s, g_b])
        return self._with_springs(
            q, e_s + e_b, grad, [h_s, h_b] if want_hessian else None, want_hessian
        )

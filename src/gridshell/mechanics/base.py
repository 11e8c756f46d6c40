"""What the elastic models of a rod network share: DOF layout, prescribed ends, masses, body
forces, strains and optional spring joints.

DOF vector: node positions ``x`` (3 per node, m) first, then (full model only) one twist angle
per edge (rad). Energies in J, gradients in N (or N m for twist DOFs), Hessians accordingly.
Concrete models (:mod:`gridshell.mechanics.centreline`, :mod:`gridshell.mechanics.full`) add
``evaluate`` and ``energies``; together they satisfy :class:`gridshell.solvers.RodModel`.
"""

from __future__ import annotations

import numpy as np

from gridshell.mechanics.joints import SpringJoints
from gridshell.mechanics.network import RodNetwork
from gridshell.mechanics.section import Section
from gridshell.mechanics.symmetry import symmetric_dofmap
from gridshell.solvers.assembly import DofAssembler
from gridshell.solvers.dofmap import DofMap, node_dofs


class NetworkModel:
    """Shared parts of the models: position DOFs, prescribed ends, masses, body forces, spring
    joints. Subclasses set ``name`` and implement ``evaluate`` and ``energies``."""

    name = "abstract"
    #: Edges whose twist angle is held at zero (a gauge of the full model); none here.
    gauge_edges = np.zeros(0, dtype=np.int64)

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
        self.fixed = node_dofs(network.fixed_nodes[None, :]).ravel()
        self.EA = np.full(network.n_edges, section.EA)

    def build_assembler(self, element_dofs: list[np.ndarray], extra_fixed=()) -> DofAssembler:
        """Fix the prescribed DOFs (and ``extra_fixed``), number the free ones and build the
        Hessian assembler of the element DOF rows ``element_dofs`` (plus the springs')."""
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
        """Let solvers work on the unknowns of ``dofmap`` (e.g. a symmetry reduction); back on
        all free DOFs, the free-DOF assembler (and the plans it has made) serves again."""
        self.dofs = dofmap
        free = self._free_assembler
        self._assembler = free if dofmap.same_as(free.dofmap) else None

    @property
    def assembler(self) -> DofAssembler:
        """The assembler of :meth:`evaluate`'s blocks onto the unknowns of ``dofs``, built on
        first use (a solver on one element per mirror orbit may never ask for it)."""
        if self._assembler is None:
            self._assembler = DofAssembler(self.n_dofs, self.dofs, self.element_dofs)
        return self._assembler

    @assembler.setter
    def assembler(self, assembler: DofAssembler) -> None:
        self._assembler = assembler

    def mirror_dofmap(self, group: list[tuple[np.ndarray, np.ndarray]]) -> DofMap:
        """The unknowns of the configurations that the mirrors ``group`` keep
        (:func:`gridshell.mechanics.symmetry.symmetric_dofmap`)."""
        return symmetric_dofmap(self.network, self.free, group, self.reference_directors())

    def reference_directors(self) -> np.ndarray | None:
        """The reference directors a1 (E, 3) that twist angles are measured from; None
        without twist DOFs."""
        return None

    def solver_evaluate(self, q: np.ndarray, want_hessian: bool = True):
        """What the solvers minimise on their unknowns: energy (J), gradient (N), element
        Hessian blocks (or None) and the assembler of those blocks onto the unknowns; here
        :meth:`evaluate` and the model's assembler (a model may evaluate fewer elements when
        that gives the same values on the unknowns)."""
        return (*self.evaluate(q, want_hessian), self.assembler)

    def free_hessian(self, q: np.ndarray):
        """Elastic Hessian over ALL free DOFs at ``q`` (CSC), whatever unknowns the solvers use:
        a stability certificate must see asymmetric modes too."""
        _, _, blocks = self.evaluate(q, True)
        return self._free_assembler.hessian(blocks)

    def free_system(self, q: np.ndarray):
        """The same Hessian in the storage it factorises fastest in (a band in a
        bandwidth-reducing order; :meth:`gridshell.solvers.assembly.DofAssembler.system`)."""
        _, _, blocks = self.evaluate(q, True)
        return self._free_assembler.system(blocks)

    def add_springs(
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
        mass[self.n_position_dofs :] = self.section.twist_inertia * self.twist_lengths()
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

    def twist_lengths(self) -> np.ndarray:
        """Length (m) that carries each twist DOF's rotational inertia; none by default."""
        return np.zeros(0)

"""What a solver needs of a rod model: the interface the static and dynamic solvers take.

:class:`gridshell.mechanics.centreline.CentrelineModel` and
:class:`gridshell.mechanics.full.FullModel` implement it; the solvers never import them.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
import scipy.sparse as sp

from gridshell.solvers.assembly import DofAssembler
from gridshell.solvers.dofmap import DofMap


class RodNetworkLike(Protocol):
    """The part of a rod network the solvers read: which nodes move freely."""

    free_nodes: np.ndarray


class RodModel(Protocol):
    """Elastic energy of a rod network as a function of its DOF vector ``q``.

    Units: positions in m (and twist angles in rad), energies in J, gradients in N (N m for
    twist DOFs), masses in kg (kg m² for twist DOFs).
    """

    name: str
    network: RodNetworkLike
    n_dofs: int
    free: np.ndarray
    dofs: DofMap
    assembler: DofAssembler

    def evaluate(
        self, q: np.ndarray, want_hessian: bool = True
    ) -> tuple[float, np.ndarray, list[np.ndarray] | None]:
        """Energy, full gradient and element Hessian blocks (None without ``want_hessian``)."""
        ...

    def solver_evaluate(
        self, q: np.ndarray, want_hessian: bool = True
    ) -> tuple[float, np.ndarray, list[np.ndarray] | None, DofAssembler]:
        """Energy, gradient and element Hessian blocks as the solvers need them on the
        unknowns of ``dofs`` (the gradient need only be right after ``dofs.reduce``), and the
        assembler of those blocks."""
        ...

    def energies(self, q: np.ndarray) -> dict[str, float]:
        """Elastic energy split (J) by kind: stretch, bend, twist."""
        ...

    def positions(self, q: np.ndarray) -> np.ndarray:
        """Node positions (N, 3) of ``q``, in m."""
        ...

    def with_prescribed(self, q: np.ndarray, fraction: float) -> np.ndarray:
        """Copy of ``q`` with the prescribed ends at ``fraction`` of the actuation."""
        ...

    def lumped_mass(self) -> np.ndarray:
        """Diagonal mass per DOF."""
        ...

    def body_force(self, per_length: np.ndarray) -> np.ndarray:
        """Generalised force of a uniform force per unit rod length (N/m, 3 components)."""
        ...

    def use_dofmap(self, dofmap: DofMap) -> None:
        """Let the solvers work on the unknowns of ``dofmap``."""
        ...

    def free_hessian(self, q: np.ndarray) -> sp.csc_matrix:
        """Hessian over all free DOFs (for the stability certificate)."""
        ...

    def commit(self, q: np.ndarray) -> None:
        """Accept ``q`` as the converged state of a step."""
        ...

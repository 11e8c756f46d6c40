"""Spring joints: the spring methods of section 3.2, where a crossing is two coincident nodes
joined by a stiff linear spring instead of one shared node."""

from __future__ import annotations

import numpy as np

from gridshell.mechanics.energies.spring import spring_batch, spring_constants
from gridshell.mechanics.network import RodNetwork
from gridshell.solvers.assembly import scatter_gradient
from gridshell.solvers.dofmap import node_dofs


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
        self.pair_dofs = node_dofs(self.pairs)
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

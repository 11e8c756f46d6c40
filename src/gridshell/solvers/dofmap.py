"""The unknowns a solver works on, as a linear map onto the free DOFs of a model.

``q[full] = coef * r[reduced]``: each free DOF of the model is a multiple of one unknown. The
identity map (every free DOF its own unknown, coefficient 1) is the plain model; a symmetry
reduction (:mod:`gridshell.mechanics.symmetry`) maps a whole orbit of mirror-image DOFs onto one
unknown. Gradients map back with the transpose, so Newton on ``r`` minimises the same energy
restricted to the symmetric configurations.
"""

from __future__ import annotations

import numpy as np
from numba import njit


class DofMap:
    """Sparse map from ``n_reduced`` unknowns onto the free DOFs ``full`` of a model."""

    def __init__(
        self,
        full: np.ndarray,
        reduced: np.ndarray,
        coef: np.ndarray,
        n_reduced: int,
        description: str = "none",
    ):
        self.full = np.asarray(full, dtype=np.int64)
        self.reduced = np.asarray(reduced, dtype=np.int64)
        self.coef = np.asarray(coef, dtype=float)
        self.n_reduced = int(n_reduced)
        self.description = description
        self._norm = np.bincount(self.reduced, weights=self.coef**2, minlength=self.n_reduced)
        self._length = int(self.full.max(initial=-1)) + 1  # DOFs a full vector needs at least

    @classmethod
    def identity(cls, free: np.ndarray) -> DofMap:
        free = np.asarray(free, dtype=np.int64)
        return cls(free, np.arange(len(free)), np.ones(len(free)), len(free))

    def same_as(self, other: DofMap) -> bool:
        """Does ``other`` map the same unknowns onto the same DOFs with the same coefficients
        (whatever its description)?"""
        return self.n_reduced == other.n_reduced and all(
            np.array_equal(a, b)
            for a, b in (
                (self.full, other.full),
                (self.reduced, other.reduced),
                (self.coef, other.coef),
            )
        )

    def expand(self, r: np.ndarray, template: np.ndarray) -> np.ndarray:
        """Full DOF vector: ``template`` (prescribed values) with the mapped DOFs set from r."""
        r = np.asarray(r, dtype=float)
        if r.shape != (self.n_reduced,) or template.shape[0] < self._length:
            raise ValueError(
                f"expected {self.n_reduced} unknowns and at least {self._length} DOFs, got "
                f"{r.shape} unknowns and {template.shape[0]} DOFs"
            )
        return _expand(self.full, self.reduced, self.coef, r, template)

    def restrict(self, q: np.ndarray) -> np.ndarray:
        """Unknowns of the mapped configuration nearest to ``q`` (least squares; exact when q is
        in the range of the map)."""
        return self.reduce(q) / self._norm

    def reduce(self, gradient: np.ndarray) -> np.ndarray:
        """Gradient with respect to the unknowns (transpose of the map)."""
        return _transpose(self.full, self.reduced, self.coef, self.n_reduced, gradient)


@njit(cache=True)
def _expand(full, reduced, coef, r, template):
    """A copy of ``template`` with q[full[i]] = coef[i] r[reduced[i]] (one pass)."""
    q = template.copy()
    for i in range(full.shape[0]):
        q[full[i]] = coef[i] * r[reduced[i]]
    return q


@njit(cache=True)
def _transpose(full, reduced, coef, n_reduced, values):
    """S^T values: out[reduced[i]] += coef[i] values[full[i]] in the order of i, as
    np.bincount(reduced, weights=coef * values[full]) sums (one pass, no temporaries)."""
    out = np.zeros(n_reduced)
    for i in range(full.shape[0]):
        out[reduced[i]] += coef[i] * values[full[i]]
    return out


def node_dofs(nodes: np.ndarray) -> np.ndarray:
    """(k, 3 * len) global position DOFs of node index rows (k, len)."""
    nodes = np.atleast_2d(nodes)
    return (3 * nodes[..., None] + np.arange(3)).reshape(nodes.shape[0], -1)

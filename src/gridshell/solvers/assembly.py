"""Sparse assembly of element Hessians into the solver's system through a :class:`DofMap`.

The sparsity pattern is fixed for a network, so it is analysed once: every element-Hessian entry
gets the slot of its (row, column) in a CSC matrix over the unknowns and the product of the two
map coefficients, and each Newton iteration only sums weighted values into slots
(``np.bincount``), with no sorting or index work. With the identity map this is the usual
free-DOF Hessian; with a symmetry map it is S^T H S.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csc_matrix

from gridshell.solvers.dofmap import DofMap
from gridshell.solvers.linalg import DENSE_LIMIT


class DofAssembler:
    """Scatter element blocks with global DOF indices into the Hessian over the unknowns.

    ``element_dofs`` is a list of (k, d) int arrays, one per element family (stretching,
    bending, ...), giving the global DOF of each local DOF.
    """

    def __init__(self, n_dofs: int, dofmap: DofMap, element_dofs: list[np.ndarray]):
        self.n_dofs = n_dofs
        self.n = dofmap.n_reduced
        local = np.full(n_dofs, -1, dtype=np.int64)
        local[dofmap.full] = dofmap.reduced
        coef = np.zeros(n_dofs)
        coef[dofmap.full] = dofmap.coef
        rows, cols, weights = [], [], []
        for dofs in element_dofs:
            d = dofs.shape[1]
            r, c = np.repeat(dofs, d, axis=1).ravel(), np.tile(dofs, (1, d)).ravel()
            rows.append(local[r]), cols.append(local[c]), weights.append(coef[r] * coef[c])
        # the diagonal family (masses, damping) is always in the pattern
        rows.append(dofmap.reduced), cols.append(dofmap.reduced), weights.append(dofmap.coef**2)
        self._diagonal_dofs = dofmap.full
        rows, cols, weights = map(np.concatenate, (rows, cols, weights))
        self._keep = (rows >= 0) & (cols >= 0)
        self._weights = weights[self._keep]
        key = cols[self._keep] * self.n + rows[self._keep]  # CSC order: column major
        unique, self._slot = np.unique(key, return_inverse=True)
        self._keys = unique
        self._indices = (unique % self.n).astype(np.int32)
        counts = np.bincount(unique // self.n, minlength=self.n)
        self._indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
        self._nnz = len(unique)

    def hessian(self, blocks: list[np.ndarray], diagonal: np.ndarray | None = None):
        """Hessian over the unknowns from element Hessians (same order as ``element_dofs``):
        a dense array up to ``DENSE_LIMIT`` unknowns, a CSC matrix above.

        ``diagonal`` (length n_dofs) is added to the diagonal of the model's Hessian (masses,
        damping) when given.
        """
        extra = (
            np.zeros(len(self._diagonal_dofs))
            if diagonal is None
            else diagonal[self._diagonal_dofs]
        )
        values = np.concatenate([b.reshape(-1) for b in blocks] + [extra])[self._keep]
        data = np.bincount(self._slot, weights=values * self._weights, minlength=self._nnz)
        if self.n <= DENSE_LIMIT:  # small systems factorise fastest as dense arrays
            dense = np.zeros(self.n * self.n)
            dense[self._keys] = data
            return dense.reshape(self.n, self.n)  # symmetric: column-major keys are fine
        # a fresh matrix object per call (callers keep factorisations of earlier ones), built
        # without scipy's format checks: the pattern is canonical by construction
        matrix = csc_matrix((self.n, self.n))
        matrix.data, matrix.indices, matrix.indptr = data, self._indices, self._indptr
        matrix.has_sorted_indices = True
        matrix.has_canonical_format = True
        return matrix


def scatter_gradient(
    n_dofs: int, element_dofs: list[np.ndarray], grads: list[np.ndarray]
) -> np.ndarray:
    """Global gradient (length n_dofs) from element gradients."""
    out = np.zeros(n_dofs)
    for dofs, g in zip(element_dofs, grads, strict=True):
        out += np.bincount(dofs.ravel(), weights=g.ravel(), minlength=n_dofs)
    return out

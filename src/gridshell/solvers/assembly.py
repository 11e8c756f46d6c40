"""Assembly of element Hessians into the solver's system through a :class:`DofMap`.

The sparsity pattern is fixed for a network, so it is analysed once: every element-Hessian entry
gets its weight (the product of the two map coefficients) and its slot in the output, and each
Newton iteration only adds weighted values into slots (a numba loop; no sorting, no index work,
no temporary arrays). Two outputs share the analysis: the CSC matrix of the Hessian over the
unknowns (:meth:`DofAssembler.hessian`) and the lower band of the same matrix in a
bandwidth-reducing order (:meth:`DofAssembler.system`), which Newton factorises. With the
identity map this is the usual free-DOF Hessian; with a symmetry map it is S^T H S.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.sparse import csc_matrix, csr_matrix
from scipy.sparse.csgraph import reverse_cuthill_mckee

from gridshell.solvers.banded import SymmetricBand
from gridshell.solvers.dofmap import DofMap
from gridshell.solvers.linalg import DENSE_LIMIT

BAND_WORK_LIMIT = 1e8
"""Largest n (bandwidth + 1)² (the multiply-adds of a banded Cholesky) for which
:meth:`DofAssembler.system` returns a band; wider systems factorise faster as sparse LU."""


@njit(cache=True)
def _csc_pattern(rows, cols, n):
    """CSC pattern of the entries (rows[i], cols[i]) of an n x n matrix, duplicates merged and
    rows sorted in each column: (indptr, indices, slot of every entry)."""
    m = rows.shape[0]
    start = np.zeros(n + 1, np.int64)
    for i in range(m):
        start[cols[i] + 1] += 1
    for j in range(n):
        start[j + 1] += start[j]
    by_column = np.empty(m, np.int64)
    fill = start[:-1].copy()
    for i in range(m):
        by_column[fill[cols[i]]] = i
        fill[cols[i]] += 1
    seen = np.full(n, -1, np.int64)
    position = np.empty(n, np.int64)
    indptr = np.zeros(n + 1, np.int64)
    indices = np.empty(m, np.int64)
    slot = np.empty(m, np.int64)
    nnz = 0
    for j in range(n):
        first = nnz
        for k in range(start[j], start[j + 1]):
            r = rows[by_column[k]]
            if seen[r] != j:
                seen[r] = j
                indices[nnz] = r
                nnz += 1
        for p in range(first + 1, nnz):  # insertion sort: a column holds a few dozen rows
            r, q = indices[p], p
            while q > first and indices[q - 1] > r:
                indices[q] = indices[q - 1]
                q -= 1
            indices[q] = r
        indptr[j + 1] = nnz
        for p in range(first, nnz):
            position[indices[p]] = p
        for k in range(start[j], start[j + 1]):
            slot[by_column[k]] = position[rows[by_column[k]]]
    return indptr, indices[:nnz].copy(), slot


@njit(cache=True)
def _block_entries(dofs, local, coef):
    """Entries of the (k, d, d) blocks of elements with DOF rows ``dofs`` (k, d) that join two
    unknowns: (flat index in the blocks, row unknown, column unknown, weight)."""
    k, d = dofs.shape
    count = 0
    for e in range(k):
        inside = 0
        for a in range(d):
            inside += local[dofs[e, a]] >= 0
        count += inside * inside
    source = np.empty(count, np.int64)
    rows = np.empty(count, np.int64)
    cols = np.empty(count, np.int64)
    weights = np.empty(count)
    i = 0
    for e in range(k):
        for a in range(d):
            r = dofs[e, a]
            if local[r] < 0:
                continue
            for b in range(d):
                c = dofs[e, b]
                if local[c] >= 0:
                    source[i] = (e * d + a) * d + b
                    rows[i], cols[i] = local[r], local[c]
                    weights[i] = coef[r] * coef[c]
                    i += 1
    return source, rows, cols, weights


@njit(cache=True)
def _bandwidth(indices, indptr, inverse):
    """Largest |inverse[i] - inverse[j]| over the entries (i, j) of a CSC pattern."""
    width = 0
    for j in range(indptr.shape[0] - 1):
        for p in range(indptr[j], indptr[j + 1]):
            width = max(width, abs(inverse[indices[p]] - inverse[j]))
    return width


@njit(cache=True)
def _band_entries(source, rows, cols, weights, inverse, bandwidth):
    """The entries (rows[i], cols[i]) in the lower band of the matrix reordered by ``inverse``
    (new index of each unknown), in their given order: (source, flat index in the Fortran
    (bandwidth + 1, n) band storage (i - j, j), weight)."""
    count = 0
    for e in range(rows.shape[0]):
        count += inverse[rows[e]] >= inverse[cols[e]]
    out_source = np.empty(count, np.int64)
    target = np.empty(count, np.int64)
    out_weights = np.empty(count)
    k = 0
    for e in range(rows.shape[0]):
        i, j = inverse[rows[e]], inverse[cols[e]]
        if i >= j:
            out_source[k] = source[e]
            target[k] = j * (bandwidth + 1) + (i - j)
            out_weights[k] = weights[e]
            k += 1
    return out_source, target, out_weights


@njit(cache=True)
def _add_at(out, index, values):
    """out[index[i]] += values[i], in order."""
    for i in range(index.shape[0]):
        out[index[i]] += values[i]


@njit(cache=True)
def _scatter_add(out, values, source, target, weights):
    """out[target[i]] += weights[i] * values[source[i]], in order."""
    for i in range(source.shape[0]):
        out[target[i]] += weights[i] * values[source[i]]


def _narrow(index: np.ndarray) -> np.ndarray:
    """``index`` as int32 when it fits (less memory to read per assembly)."""
    fits = index.size == 0 or int(index.max()) < np.iinfo(np.int32).max
    return index.astype(np.int32) if fits else index


class _Plan:
    """Where each family's entries go: per family (source, target, weights) arrays."""

    def __init__(self, size: int, parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]]):
        self.size = size
        self.parts = [(_narrow(source), _narrow(target), w) for source, target, w in parts]

    def scatter(self, values: list[np.ndarray | None]) -> np.ndarray:
        out = np.zeros(self.size)
        for v, (source, target, weights) in zip(values, self.parts, strict=True):
            if v is not None:
                _scatter_add(out, v.reshape(-1), source, target, weights)
        return out


class DofAssembler:
    """Scatter element blocks with global DOF indices into the Hessian over the unknowns.

    ``element_dofs`` is a list of (k, d) int arrays, one per element family (stretching,
    bending, ...), giving the global DOF of each local DOF.
    """

    def __init__(self, n_dofs: int, dofmap: DofMap, element_dofs: list[np.ndarray]):
        self.n_dofs = n_dofs
        self.n = n = dofmap.n_reduced
        local = np.full(n_dofs, -1, dtype=np.int64)
        local[dofmap.full] = dofmap.reduced
        coef = np.zeros(n_dofs)
        coef[dofmap.full] = dofmap.coef
        # (source, rows, cols, weights) per family: entries between two unknowns
        families = [
            _block_entries(np.asarray(dofs, np.int64), local, coef) for dofs in element_dofs
        ]
        # the diagonal family (masses, damping) is always in the pattern
        diagonal = np.arange(len(dofmap.full))
        families.append((diagonal, dofmap.reduced, dofmap.reduced, dofmap.coef**2))
        self._diagonal_dofs = dofmap.full
        self._families = families
        rows = np.concatenate([f[1] for f in families])
        cols = np.concatenate([f[2] for f in families])
        indptr, indices, slot = _csc_pattern(rows, cols, n)
        self._indptr, self._indices = indptr.astype(np.int32), indices.astype(np.int32)
        self._slot = slot  # of each family's entries in turn, in the CSC data
        self._csc = None  # plan of the CSC data, built on the first call of hessian()
        self._band = None  # (plan, perm, bandwidth), built on the first call of system()
        self._element_dofs = element_dofs
        self.dofmap = dofmap

    def _values(self, blocks: list[np.ndarray], diagonal: np.ndarray | None):
        return [*blocks, None if diagonal is None else diagonal[self._diagonal_dofs]]

    def hessian(self, blocks: list[np.ndarray], diagonal: np.ndarray | None = None):
        """Hessian over the unknowns from element Hessians (same order as ``element_dofs``):
        a dense array up to ``DENSE_LIMIT`` unknowns, a CSC matrix above.

        ``diagonal`` (length n_dofs) is added to the diagonal of the model's Hessian (masses,
        damping) when given.
        """
        if self._csc is None:
            ends = np.cumsum([len(f[0]) for f in self._families])
            slots = np.split(self._slot, ends[:-1])
            self._csc = _Plan(
                len(self._indices),
                [(f[0], s, f[3]) for f, s in zip(self._families, slots, strict=True)],
            )
        data = self._csc.scatter(self._values(blocks, diagonal))
        if self.n <= DENSE_LIMIT:  # small: dense, as the stability certificate reads it
            columns = np.repeat(np.arange(self.n), np.diff(self._indptr))
            dense = np.zeros(self.n * self.n)
            dense[self._indices * self.n + columns] = data
            return dense.reshape(self.n, self.n)
        # a fresh matrix object per call (callers keep factorisations of earlier ones), built
        # without scipy's format checks: the pattern is canonical by construction
        matrix = csc_matrix((self.n, self.n))
        matrix.data, matrix.indices, matrix.indptr = data, self._indices, self._indptr
        matrix.has_sorted_indices = True
        matrix.has_canonical_format = True
        return matrix

    def system(self, blocks: list[np.ndarray], diagonal: np.ndarray | None = None):
        """The same Hessian in the storage Newton factorises fastest: a
        :class:`~gridshell.solvers.banded.SymmetricBand` in a bandwidth-reducing order, or
        :meth:`hessian`'s matrix when the band would be too wide (``BAND_WORK_LIMIT``)."""
        if self._band is None:
            self._band = self._band_plan()
        plan, perm, bandwidth = self._band
        if plan is None:
            return self.hessian(blocks, diagonal)
        band = plan.scatter(self._values(blocks, diagonal))
        return SymmetricBand(
            band.reshape(bandwidth + 1, self.n, order="F"), perm, (self._indices, self._indptr)
        )

    def product(self, blocks: list[np.ndarray], vector: np.ndarray) -> np.ndarray:
        """S^T H v: the model's Hessian (element blocks, over all DOFs) times a full DOF
        vector, mapped onto the unknowns (N for v in m): e.g. the force change that moving
        the prescribed DOFs by v causes on the unknowns."""
        products = [
            np.einsum("kij,kj->ki", h, vector[dofs])
            for dofs, h in zip(self._element_dofs, blocks, strict=True)
        ]
        return self.dofmap.reduce(scatter_gradient(self.n_dofs, self._element_dofs, products))

    def _band_plan(self):
        """(plan, perm, bandwidth) of the lower band in the narrower of the given order and
        reverse Cuthill-McKee; plan is None when the band does not pay."""
        n = self.n
        pattern = csr_matrix((np.ones(len(self._indices)), self._indices, self._indptr), (n, n))
        candidates = [np.arange(n)]
        if n > 0:
            candidates.append(reverse_cuthill_mckee(pattern, symmetric_mode=True))
        best = None
        for perm in candidates:
            inverse = np.empty(n, dtype=np.int64)
            inverse[perm] = np.arange(n)
            width = int(_bandwidth(self._indices, self._indptr, inverse))
            if best is None or width < best[2]:
                best = (inverse, perm.astype(np.int64), width)
        inverse, perm, bandwidth = best
        if n * (bandwidth + 1) ** 2 > BAND_WORK_LIMIT:
            return None, perm, bandwidth
        parts = [_band_entries(*family, inverse, bandwidth) for family in self._families]
        return _Plan(n * (bandwidth + 1), parts), perm, bandwidth


def scatter_gradient(
    n_dofs: int, element_dofs: list[np.ndarray], grads: list[np.ndarray]
) -> np.ndarray:
    """Global gradient (length n_dofs) from element gradients."""
    out = np.zeros(n_dofs)
    for dofs, g in zip(element_dofs, grads, strict=True):
        family = np.zeros(n_dofs)  # summed per family first, as np.bincount would
        _add_at(family, dofs.reshape(-1), g.reshape(-1))
        out += family
    return out

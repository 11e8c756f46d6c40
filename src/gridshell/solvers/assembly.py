"""Assembly of element Hessians into the solver's system through a :class:`DofMap`.

The sparsity pattern is fixed for a network, so it is analysed once. Every element family
(stretching, bending, ...) is kept at element level: the unknown each local DOF maps to (or -1)
and its map coefficient. Each Newton iteration then adds weighted block values into their
slots in a numba loop over the elements, in a fixed order (no sorting, no index work, no
temporary arrays); the slot of an entry is computed in the loop from the unknowns' positions,
so the analysis stores nothing per entry. Two outputs share it: the lower band of the Hessian
over the unknowns in a bandwidth-reducing order (:meth:`DofAssembler.system`), which Newton
factorises, and the CSC matrix of the same Hessian (:meth:`DofAssembler.hessian`), whose
per-entry slots are found on first use. With the identity map this is the usual free-DOF
Hessian; with a symmetry map it is S^T H S.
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
def _incidence(unknowns, n):
    """(start, elements) of the unknowns' element lists over the stacked families
    ``unknowns`` (K, d), -1 padded: elements[start[j]:start[j + 1]] hold unknown j."""
    k, d = unknowns.shape
    start = np.zeros(n + 1, np.int64)
    for e in range(k):
        for a in range(d):
            if unknowns[e, a] >= 0:
                start[unknowns[e, a] + 1] += 1
    for j in range(n):
        start[j + 1] += start[j]
    fill = start[:-1].copy()
    elements = np.empty(start[n], np.int64)
    for e in range(k):
        for a in range(d):
            j = unknowns[e, a]
            if j >= 0:
                elements[fill[j]] = e
                fill[j] += 1
    return start, elements


@njit(cache=True)
def _column_rows(unknowns, start, elements, j, seen, out, count):
    """Write the unknowns coupled to unknown j (those sharing an element with it) into
    out[count:], each once (``seen`` marks them with j); returns the new count."""
    d = unknowns.shape[1]
    for p in range(start[j], start[j + 1]):
        e = elements[p]
        for a in range(d):
            r = unknowns[e, a]
            if r >= 0 and seen[r] != j:
                seen[r] = j
                out[count] = r
                count += 1
    return count


@njit(cache=True)
def _csc_pattern(unknowns, n):
    """CSC pattern (indptr, indices, rows sorted in each column) of the Hessian over n unknowns
    whose elements couple the unknowns of each row of ``unknowns`` (K, d), -1 padded. The rows
    of each column are gathered unsorted (into room for every element's d² couplings), then
    sorted by one transposition (the pattern is symmetric, and a transposition lists each
    column's rows in increasing order)."""
    start, elements = _incidence(unknowns, n)
    room = 0
    for e in range(unknowns.shape[0]):
        valid = 0
        for a in range(unknowns.shape[1]):
            valid += unknowns[e, a] >= 0
        room += valid * valid
    seen = np.full(n, -1, np.int64)
    unsorted = np.empty(room, np.int64)
    indptr = np.zeros(n + 1, np.int64)
    for j in range(n):
        indptr[j + 1] = _column_rows(unknowns, start, elements, j, seen, unsorted, indptr[j])
    indices = np.empty(indptr[n], np.int64)
    fill = indptr[:-1].copy()
    for j in range(n):
        for p in range(indptr[j], indptr[j + 1]):
            r = unsorted[p]
            indices[fill[r]] = j
            fill[r] += 1
    return indptr, indices


@njit(cache=True)
def graph_pattern(n, i, j):
    """CSR pattern (indptr, indices; int32) of the n-node graph with the arcs (i[k], j[k]):
    each row's columns sorted, a repeated arc once (what scipy's COO to CSR conversion gives,
    without its format checks). Rows are short (a node's few neighbours): insertion sort."""
    indptr = np.zeros(n + 1, np.int32)
    for k in range(i.shape[0]):
        indptr[i[k] + 1] += 1
    for r in range(n):
        indptr[r + 1] += indptr[r]
    indices = np.empty(i.shape[0], np.int32)
    fill = indptr[:-1].copy()
    for k in range(i.shape[0]):
        indices[fill[i[k]]] = j[k]
        fill[i[k]] += 1
    count = 0
    for r in range(n):
        first = count
        for p in range(indptr[r], indptr[r + 1]):
            value = indices[p]
            q = count  # insert value into the sorted indices[first:count], once
            while q > first and indices[q - 1] > value:
                q -= 1
            if q > first and indices[q - 1] == value:
                continue
            for s in range(count, q, -1):
                indices[s] = indices[s - 1]
            indices[q] = value
            count += 1
        indptr[r] = first
    indptr[n] = count
    return indptr, indices[:count]


def reverse_cuthill_mckee_of(indptr: np.ndarray, indices: np.ndarray, n: int) -> np.ndarray:
    """scipy's reverse Cuthill-McKee order (int32, as scipy gives it) of the symmetric pattern
    ``indptr``, ``indices`` (int32, rows sorted, no duplicates)."""
    pattern = csr_matrix((np.ones(len(indices)), indices, indptr), shape=(n, n), copy=False)
    return reverse_cuthill_mckee(pattern, symmetric_mode=True)


@njit(cache=True)
def _csc_slots(unknowns, indptr, indices):
    """Slot in the CSC data of every entry (e, a, b) of elements with unknowns (k, d): the
    position of row unknowns[e, a] in column unknowns[e, b] (binary search), -1 where either
    is not an unknown."""
    k, d = unknowns.shape
    slots = np.full((k, d, d), -1, np.int32)
    for e in range(k):
        for b in range(d):
            j = unknowns[e, b]
            if j < 0:
                continue
            for a in range(d):
                r = unknowns[e, a]
                if r < 0:
                    continue
                lo, hi = indptr[j], indptr[j + 1] - 1
                while lo < hi:
                    mid = (lo + hi) // 2
                    if indices[mid] < r:
                        lo = mid + 1
                    else:
                        hi = mid
                slots[e, a, b] = lo
    return slots


@njit(cache=True)
def _bandwidth(indices, indptr, inverse):
    """Largest |inverse[i] - inverse[j]| over the entries (i, j) of a CSC pattern."""
    width = 0
    for j in range(indptr.shape[0] - 1):
        for p in range(indptr[j], indptr[j + 1]):
            width = max(width, abs(inverse[indices[p]] - inverse[j]))
    return width


@njit(cache=True)
def _scatter_csc(out, values, slots, coef):
    """out[slots[e, a, b]] += (coef[e, a] coef[e, b]) values[e, a, b], in element order."""
    k, d = coef.shape
    for e in range(k):
        for a in range(d):
            for b in range(d):
                s = slots[e, a, b]
                if s >= 0:
                    out[s] += (coef[e, a] * coef[e, b]) * values[e, a, b]


@njit(cache=True)
def _band_entries(position, coef, bandwidth):
    """The entries (e, a, b) of element blocks in the lower band, in block order: (source:
    flat index in the (k, d, d) blocks, target: flat index (i - j, j) in the Fortran
    (bandwidth + 1, n) band storage, weight coef[e, a] coef[e, b]), for the reordered
    unknowns i = position[e, a], j = position[e, b] (-1: not an unknown), i >= j."""
    k, d = position.shape
    count = 0
    for e in range(k):
        for a in range(d):
            for b in range(d):
                count += 0 <= position[e, b] <= position[e, a]
    source = np.empty(count, np.int32)
    target = np.empty(count, np.int32)
    weight = np.empty(count)
    n = 0
    for e in range(k):
        for a in range(d):
            i = position[e, a]
            for b in range(d):
                j = position[e, b]
                if 0 <= j <= i:
                    source[n] = (e * d + a) * d + b
                    target[n] = j * (bandwidth + 1) + i - j
                    weight[n] = coef[e, a] * coef[e, b]
                    n += 1
    return source, target, weight


@njit(cache=True)
def _scatter_add(out, values, source, target, weights):
    """out[target[i]] += weights[i] * values[source[i]], in order."""
    for i in range(source.shape[0]):
        out[target[i]] += weights[i] * values[source[i]]


@njit(cache=True)
def add_family(out, dofs, grads):
    """out += the element gradients ``grads`` (k, d) summed onto their global DOFs ``dofs``
    (k, d): the family's sum is formed first, in element order, then added (so the families of
    a model add up the same way whoever sums them)."""
    family = np.zeros(out.shape[0])
    k, d = dofs.shape
    for e in range(k):
        for a in range(d):
            family[dofs[e, a]] += grads[e, a]
    for i in range(out.shape[0]):
        out[i] += family[i]


def _padded(unknowns: list[np.ndarray]) -> np.ndarray:
    """The families' unknowns (k_f, d_f) stacked into one (K, max d_f) array, -1 padded."""
    width = max((u.shape[1] for u in unknowns), default=1)
    out = np.full((sum(len(u) for u in unknowns), width), -1, dtype=np.int64)
    row = 0
    for u in unknowns:
        out[row : row + len(u), : u.shape[1]] = u
        row += len(u)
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
        # per family: (unknown of each local DOF or -1, its map coefficient); the last family
        # is the diagonal one (masses, damping), always in the pattern
        self._families = [(local[dofs], coef[dofs]) for dofs in element_dofs]
        self._families.append((dofmap.reduced[:, None], dofmap.coef[:, None]))
        self._diagonal_dofs = dofmap.full
        indptr, indices = _csc_pattern(_padded([u for u, _ in self._families]), n)
        self._indptr, self._indices = indptr.astype(np.int32), indices.astype(np.int32)
        self._slots = None  # CSC slots per family, found on the first call of hessian()
        self._band = None  # (band entries per family, perm, bandwidth), built by system()
        self._element_dofs = element_dofs
        self.dofmap = dofmap

    def _values(self, blocks: list[np.ndarray], diagonal: np.ndarray | None):
        """Element blocks per family (k, d, d), the diagonal family's as (k, 1, 1) or None."""
        return [
            *blocks,
            None if diagonal is None else diagonal[self._diagonal_dofs].reshape(-1, 1, 1),
        ]

    def hessian(self, blocks: list[np.ndarray], diagonal: np.ndarray | None = None):
        """Hessian over the unknowns from element Hessians (same order as ``element_dofs``):
        a dense array up to ``DENSE_LIMIT`` unknowns, a CSC matrix above.

        ``diagonal`` (length n_dofs) is added to the diagonal of the model's Hessian (masses,
        damping) when given.
        """
        if self._slots is None:
            self._slots = [
                _csc_slots(unknowns, self._indptr, self._indices) for unknowns, _ in self._families
            ]
        data = np.zeros(len(self._indices))
        for values, slots, (_, coef) in zip(
            self._values(blocks, diagonal), self._slots, self._families, strict=True
        ):
            if values is not None:
                _scatter_csc(data, values, slots, coef)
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
        entries, perm, bandwidth = self._band
        if entries is None:
            return self.hessian(blocks, diagonal)
        band = np.zeros(self.n * (bandwidth + 1))
        for values, family in zip(self._values(blocks, diagonal), entries, strict=True):
            if values is not None:
                _scatter_add(band, values.reshape(-1), *family)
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
        """(per family: its ``_band_entries``; perm; bandwidth) of the lower band in the
        narrower of the given order and reverse Cuthill-McKee; the entries are None when the
        band does not pay."""
        n = self.n
        candidates = [np.arange(n)]
        if n > 0:
            candidates.append(reverse_cuthill_mckee_of(self._indptr, self._indices, n))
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
        entries = [
            _band_entries(np.where(unknowns >= 0, inverse[unknowns], -1), coef, bandwidth)
            for unknowns, coef in self._families
        ]
        return entries, perm, bandwidth


def scatter_gradient(
    n_dofs: int, element_dofs: list[np.ndarray], grads: list[np.ndarray]
) -> np.ndarray:
    """Global gradient (length n_dofs) from element gradients."""
    out = np.zeros(n_dofs)
    for dofs, g in zip(element_dofs, grads, strict=True):
        add_family(out, dofs.reshape(-1, 1), g.reshape(-1, 1))
    return out

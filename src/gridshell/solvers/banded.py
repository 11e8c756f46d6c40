"""Symmetric band matrices: the Newton system of a rod network and its LAPACK factorisations.

The Hessian of a rod network couples each node to a few neighbours along its rods and at its
crossings, so in a bandwidth-reducing order (reverse Cuthill-McKee) every unknown couples only
to unknowns at most ``bandwidth`` places away. Such a matrix is stored as its lower band and
factorised by banded LAPACK in O(n bandwidth²) operations: Cholesky (``pbtrf``), which succeeds
exactly when the matrix is positive definite, and LU with partial pivoting (``gbtrf``) for
indefinite systems.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg.blas import dsbmv
from scipy.linalg.lapack import dgbtrf, dgbtrs, dpbtrf, dpbtrs
from scipy.sparse import csc_matrix


class SymmetricBand:
    """Symmetric n x n matrix H stored as the lower band of ``B = H[perm][:, perm]``.

    ``band`` is LAPACK lower band storage, (bandwidth + 1, n) in Fortran order:
    ``band[i - j, j] = B[i, j]`` for ``0 <= i - j <= bandwidth``. ``pattern`` (CSC ``indices``,
    ``indptr`` of H) is the structural pattern :meth:`tocsc` reproduces; without it every band
    entry is structural.
    """

    def __init__(self, band: np.ndarray, perm: np.ndarray, pattern=None):
        self.band = band
        self.perm = perm
        self.pattern = pattern
        n = band.shape[1]
        self.shape = (n, n)

    @property
    def bandwidth(self) -> int:
        return self.band.shape[0] - 1

    def __matmul__(self, v: np.ndarray) -> np.ndarray:
        """H v for a vector v."""
        out = np.empty_like(v, dtype=float)
        out[self.perm] = dsbmv(self.bandwidth, 1.0, self.band, v[self.perm], lower=1)
        return out

    def diagonal(self) -> np.ndarray:
        out = np.empty(self.shape[0])
        out[self.perm] = self.band[0]
        return out

    def shifted(self, mu: float) -> SymmetricBand:
        """H + mu I."""
        band = self.band.copy(order="F")
        band[0] += mu
        return SymmetricBand(band, self.perm, self.pattern)

    def toarray(self) -> np.ndarray:
        n, b = self.shape[0], self.bandwidth
        permuted = np.zeros((n, n))
        for k in range(b + 1):
            idx = np.arange(n - k)
            permuted[idx + k, idx] = self.band[k, : n - k]
            permuted[idx, idx + k] = self.band[k, : n - k]
        out = np.empty((n, n))
        out[np.ix_(self.perm, self.perm)] = permuted
        return out

    def tocsc(self) -> csc_matrix:
        """H as a CSC matrix on ``pattern`` (explicit zeros kept, so sparse orderings see the
        same structure)."""
        n = self.shape[0]
        if self.pattern is None:
            return csc_matrix(self.toarray())
        indices, indptr = self.pattern
        inverse = np.empty(n, dtype=np.int64)
        inverse[self.perm] = np.arange(n)
        rows = inverse[indices]
        cols = inverse[np.repeat(np.arange(n), np.diff(indptr))]
        low, high = np.maximum(rows, cols), np.minimum(rows, cols)
        data = self.band[low - high, high]
        return csc_matrix((data, indices, indptr), shape=(n, n))

    def cholesky(self, shift: float = 0.0) -> BandCholesky | None:
        """Cholesky factor of H + ``shift`` I, or None when that is not positive definite (or
        not finite). A shift factorises a shifted copy in place: one copy of the band, not
        the two of ``shifted(shift).cholesky()``, the same factor."""
        if shift:
            band = self.band.copy(order="F")
            band[0] += shift
            factor, info = dpbtrf(band, lower=1, overwrite_ab=1)
        else:
            factor, info = dpbtrf(self.band, lower=1)
        # the diagonal is finite when its sum is: its entries (square roots of the pivots) are
        # at most sqrt(DBL_MAX) ~ 1.3e154, so their sum cannot overflow
        if info != 0 or not math.isfinite(factor[0].sum()):
            return None
        return BandCholesky(factor, self.perm)

    def solve_pivoted(self, rhs: np.ndarray) -> np.ndarray | None:
        """Solution of H x = rhs by banded LU with partial pivoting (None when singular)."""
        n, b = self.shape[0], self.bandwidth
        general = np.zeros((3 * b + 1, n), order="F")  # rows b..3b hold the matrix, 0..b-1 fill
        general[2 * b :] = self.band
        for k in range(1, b + 1):
            general[2 * b - k, k:] = self.band[k, : n - k]
        lu, pivots, info = dgbtrf(general, b, b, overwrite_ab=1)
        if info != 0:
            return None
        y, info = dgbtrs(lu, b, b, rhs[self.perm], pivots)
        out = np.empty_like(y)
        out[self.perm] = y
        return out


class BandCholesky:
    """Cholesky factor of a :class:`SymmetricBand` (lower band, permuted order)."""

    def __init__(self, factor: np.ndarray, perm: np.ndarray):
        self._factor = factor
        self._perm = perm

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        y, _ = dpbtrs(self._factor, rhs[self._perm], lower=1)
        out = np.empty_like(y)
        out[self._perm] = y
        return out

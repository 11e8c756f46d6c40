"""Factorisations of symmetric Hessians: banded, dense or sparse, by the storage given.

Newton's systems come as :class:`~gridshell.solvers.banded.SymmetricBand` (banded LAPACK);
matrices assembled for other uses as dense arrays (small) or CSC matrices (sparse SuperLU).
All answer the same questions: is H positive definite (with a reusable factor if so), the
solution of an indefinite system, and a direction of negative curvature. The direction is
computed as for the dense or sparse matrix of the same size (``DENSE_LIMIT``), whatever the
storage, so it does not depend on how H was stored.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import LinAlgError, cho_factor, cho_solve, eigh, lu_factor, lu_solve
from scipy.sparse import identity, issparse
from scipy.sparse.linalg import LinearOperator, eigsh, splu
from threadpoolctl import ThreadpoolController

from gridshell.solvers.banded import SymmetricBand

DENSE_LIMIT = 250

#: Decorator running a function with single-threaded BLAS. Our systems are small (dense ones
#: at most DENSE_LIMIT unknowns) and evaluations already run one per core, so BLAS threads
#: only wait for busy cores (on a loaded 2-core machine a two-thread dense Cholesky of a few
#: hundred unknowns is many times slower than a one-thread one).
single_threaded_blas = ThreadpoolController().wrap(limits=1, user_api="blas")


class _DenseCholesky:
    def __init__(self, factor):
        self._factor = factor

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        return cho_solve(self._factor, rhs, check_finite=False)


def factor_symmetric(H):
    """Factor a symmetric H: (factor with ``solve``, positive definite?) or (None, False).

    Band and dense: Cholesky (LAPACK pbtrf, potrf); it succeeds exactly when H is positive
    definite. Sparse: SuperLU with a symmetric fill-reducing ordering and no pivoting, so
    U = D L^T; without pivoting all pivots are positive exactly when H is positive definite, a
    Cholesky-style test (the factor is returned even when indefinite, for
    :func:`negative_curvature_direction`)."""
    if isinstance(H, SymmetricBand):
        factor = H.cholesky()
        return factor, factor is not None
    if not issparse(H):
        try:
            return _DenseCholesky(cho_factor(H, check_finite=False)), True
        except LinAlgError:
            return None, False
    try:
        lu = splu(
            H.tocsc(),
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
    except RuntimeError:
        return None, False
    pivots = lu.U.diagonal()
    return lu, bool(np.all(pivots > 0.0) and np.all(np.isfinite(pivots)))


def negative_curvature_direction(H) -> np.ndarray | None:
    """A direction v with v.H.v < 0 (None if H is positive definite).

    Dense: the eigenvector of the smallest eigenvalue. Sparse: with P H P^T = L D L^T (SuperLU,
    symmetric ordering, no pivoting, U = D L^T), the vector w solving U w = D_k e_k at the most
    negative pivot D_k satisfies w^T (P H P^T) w = D_k, so v = P^T w (``w[perm_c]``) has
    v.H.v = D_k < 0, no eigensolver. w comes from one solve with the whole factor, of H v = b
    for b = L D_k e_k permuted back (SuperLU's own triangular solves, several times faster than
    a sparse triangular solve with U alone). A band is treated as the dense or sparse matrix of
    its size."""
    if isinstance(H, SymmetricBand):
        H = H.toarray() if H.shape[0] <= DENSE_LIMIT else H.tocsc()
    if not issparse(H):
        values, vectors = eigh(H, subset_by_index=[0, 0], check_finite=False)
        return vectors[:, 0] if values[0] < 0 else None
    lu, definite = factor_symmetric(H)
    if definite or lu is None:
        return None
    pivots = lu.U.diagonal()
    k = int(np.argmin(pivots))
    L = lu.L
    rows = slice(L.indptr[k], L.indptr[k + 1])
    b = np.zeros(H.shape[0])
    b[L.indices[rows]] = pivots[k] * L.data[rows]  # L D_k e_k, so that L^-1 b = D_k e_k
    return lu.solve(b[lu.perm_r])


def solve_pivoted(H, rhs: np.ndarray) -> np.ndarray | None:
    """Solution of an indefinite system by pivoted LU, or None when singular / not finite."""
    try:
        if isinstance(H, SymmetricBand):
            d = H.solve_pivoted(rhs)
            if d is None:
                return None
        elif issparse(H):
            d = splu(H.tocsc(), permc_spec="MMD_AT_PLUS_A").solve(rhs)
        else:
            d = lu_solve(lu_factor(H, check_finite=False), rhs, check_finite=False)
    except (RuntimeError, LinAlgError, ValueError):
        return None
    return d if np.all(np.isfinite(d)) else None


def shifted(H, mu: float):
    """H + mu I in H's storage."""
    if isinstance(H, SymmetricBand):
        return H.shifted(mu)
    if issparse(H):
        return H + mu * identity(H.shape[0], format="csc")
    return H + mu * np.eye(H.shape[0])


def _shifted_factor(H, mu: float):
    """Cholesky factor of H + mu I, or None when that is not positive definite."""
    if isinstance(H, SymmetricBand):
        return H.cholesky(mu)
    factor, definite = factor_symmetric(shifted(H, mu))
    return factor if definite else None


def _shifts(mu: float, growth: float, max_tries: int) -> list[float]:
    """mu_1 = mu, mu_(k+1) = growth mu_k, ..., mu_max_tries (mu_k at index k - 1)."""
    shifts = [mu]
    for _ in range(max_tries - 1):
        shifts.append(shifts[-1] * growth)
    return shifts


def _gallop(H, shifts: list[float]):
    """(low, high, factor of H + mu_high I) for the shifts mu_k = ``shifts[k - 1]`` tried at
    k = 1, 2, 4, ... (capped at the last) until one is positive definite: mu_high the first
    definite one of these, mu_low (mu_0 = 0) the last indefinite one; factor None when none of
    them is definite."""
    low, high = 0, 1
    while True:
        factor = _shifted_factor(H, shifts[high - 1])
        if factor is not None or high == len(shifts):
            return low, high, factor
        low, high = high, min(2 * high, len(shifts))


def first_definite_shift(H, mu: float, growth: float, max_tries: int):
    """(k, factor of H + mu_k I) for the first k <= ``max_tries`` of the shifts mu_1 = mu,
    mu_(k+1) = growth mu_k that make the indefinite H positive definite, or (max_tries, None).

    A larger shift keeps a positive definite matrix positive definite, so a galloping search
    (k = 1, 2, 4, ... until definite, then bisection between the last two) finds the k that
    trying k = 1, 2, ... in turn would, with about 2 log2(k) + 1 factorisations: the shift
    needed is usually one of the first few (k = 1..4 on the gridshells)."""
    shifts = _shifts(mu, growth, max_tries)
    low, high, best = _gallop(H, shifts)
    if best is None:
        return max_tries, None
    return _bisect(H, shifts, low, high, best)


def _bisect(H, shifts: list[float], low: int, high: int, factor):
    """(k, factor of H + mu_k I): the first definite shift mu_k = ``shifts[k - 1]`` between
    the indefinite ``low`` (0: H itself) and the definite ``high`` (with its ``factor``),
    by bisection."""
    while high - low > 1:
        middle = (low + high) // 2
        narrower = _shifted_factor(H, shifts[middle - 1])
        if narrower is None:
            low = middle
        else:
            high, factor = middle, narrower
    return high, factor


#: Widest bracket (last indefinite, first definite shift), in powers of ten, that
#: :func:`lowest_mode` shifts from without narrowing it first. The galloping brackets are
#: (0, 1], (1, 2], (2, 4], (4, 8] and (8, 12]: only the last two are narrowed.
MODE_BRACKET = 2


def lowest_mode(H, tol: float = 1e-8) -> tuple[float, np.ndarray] | None:
    """Smallest eigenvalue of a symmetric H and its unit eigenvector, or None when H is positive
    definite.

    Dense (up to ``DENSE_LIMIT`` unknowns): LAPACK. Larger: shift-invert Lanczos (ARPACK) about
    -mu, with mu a diagonal shift that makes H + mu I positive definite; every eigenvalue then
    exceeds -mu, so the one nearest -mu is the smallest, and each Lanczos step is a solve with
    the Cholesky factor of H + mu I. mu is the first definite one of the shifts
    mu_k = 10^(k-1) mu_1 that the galloping phase of :func:`first_definite_shift` tries
    (k = 1, 2, 4, ...). Any definite shift gives the same eigenpair, a smaller one fewer Lanczos
    steps, and a factorisation costs as much as several of them, so the bracket (last
    indefinite, first definite shift) is bisected down to one power of ten only when it spans
    more than ``MODE_BRACKET`` of them: a shift 10^4 times -lambda_min (the 10-rod
    semi-ellipsoid's saddle, whose two lowest eigenvalues differ by 3e-4 of theirs) makes the
    two look alike to Lanczos, which then takes 1600 steps instead of about 30. Lanczos sees
    only the solves with that factor, so the eigenvector does not depend on how the shift is
    written down; the eigenvalue is recovered with the shift that was factorised. The start
    vector is fixed, so the answer is reproducible."""
    if isinstance(H, SymmetricBand) and H.shape[0] <= DENSE_LIMIT:
        H = H.toarray()
    if not issparse(H) and not isinstance(H, SymmetricBand):
        values, vectors = eigh(H, subset_by_index=[0, 0], check_finite=False)
        return (float(values[0]), vectors[:, 0]) if values[0] < 0 else None
    # no test of H itself first (callers ask about an H known to be indefinite): for a positive
    # definite H the smallest shift is definite and eigsh finds a positive eigenvalue
    diag = np.abs(H.diagonal())
    mu = 1e-6 * (diag.mean() if diag.size and diag.mean() > 0 else 1.0)
    shifts = _shifts(mu, 10.0, 12)
    low, high, factor = _gallop(H, shifts)
    if factor is None:
        return None
    if high - low > MODE_BRACKET:
        high, factor = _bisect(H, shifts, low, high, factor)
    n = H.shape[0]
    operator = LinearOperator((n, n), matvec=lambda v: H @ v, dtype=float)
    inverse = LinearOperator((n, n), matvec=factor.solve, dtype=float)
    start = np.random.default_rng(0).standard_normal(n)
    values, vectors = eigsh(
        operator, k=1, sigma=-shifts[high - 1], OPinv=inverse, v0=start, tol=tol
    )
    return (float(values[0]), vectors[:, 0]) if values[0] < 0 else None

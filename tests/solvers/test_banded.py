"""Band storage and its factorisations: the same matrix, the same definiteness verdict as the
dense and sparse factorisations, accurate solves, and the same shifts as a linear scan."""

import numpy as np
import pytest
from scipy.sparse import csc_matrix

from gridshell.solvers.banded import BandCholesky, SymmetricBand
from gridshell.solvers.linalg import (
    factor_symmetric,
    first_definite_shift,
    lowest_mode,
    negative_curvature_direction,
    shifted,
    solve_pivoted,
)


def _banded_matrix(n, bandwidth, shift, seed):
    """A random symmetric matrix of the given bandwidth, in a random order: (dense, perm)."""
    rng = np.random.default_rng(seed)
    b = np.zeros((n, n))
    for k in range(1, bandwidth + 1):
        values = rng.standard_normal(n - k) * (rng.random(n - k) < 0.6)
        b += np.diag(values, -k) + np.diag(values, k)
    b += np.diag(shift + 0.5 * rng.standard_normal(n))
    perm = rng.permutation(n)
    dense = np.empty_like(b)
    dense[np.ix_(perm, perm)] = b  # dense[perm][:, perm] = b is banded
    return dense, perm


def _band(dense, perm, bandwidth):
    """``dense`` as a SymmetricBand in the order ``perm``."""
    b = dense[np.ix_(perm, perm)]
    n = len(b)
    band = np.zeros((bandwidth + 1, n), order="F")
    for k in range(bandwidth + 1):
        band[k, : n - k] = np.diagonal(b, -k)
    return SymmetricBand(band, perm)


@pytest.mark.parametrize("seed", range(6))
def test_band_stores_the_matrix(seed):
    dense, perm = _banded_matrix(40, 5, 1.0, seed)
    H = _band(dense, perm, 5)
    v = np.random.default_rng(seed).standard_normal(40)
    np.testing.assert_array_equal(H.toarray(), dense)
    np.testing.assert_array_equal(H.tocsc().toarray(), dense)
    np.testing.assert_allclose(H @ v, dense @ v, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(H.diagonal(), np.diag(dense))
    np.testing.assert_array_equal(shifted(H, 2.5).toarray(), dense + 2.5 * np.eye(40))
    np.testing.assert_array_equal(H.toarray(), dense)  # shifting left H alone
    rhs = np.ones(40)  # the factor of a shift, in place, is the shifted band's
    np.testing.assert_array_equal(
        H.cholesky(2.5 + 6.0).solve(rhs), shifted(H, 2.5 + 6.0).cholesky().solve(rhs)
    )
    np.testing.assert_array_equal(H.toarray(), dense)


@pytest.mark.parametrize("seed", range(8))
def test_definiteness_verdict_matches_dense_sparse_and_eigenvalues(seed):
    for shift in (-1.0, 0.0, 0.5, 2.0, 3.0, 6.0):
        dense, perm = _banded_matrix(60, 4, shift, seed)
        eigen = bool(np.linalg.eigvalsh(dense)[0] > 0)
        band_factor, band = factor_symmetric(_band(dense, perm, 4))
        _, dense_verdict = factor_symmetric(dense)
        _, sparse_verdict = factor_symmetric(csc_matrix(dense))
        assert band == dense_verdict == sparse_verdict == eigen
        assert (band_factor is not None) == band


def test_definite_band_solves_accurately():
    dense, perm = _banded_matrix(80, 6, 8.0, 1)
    factor, definite = factor_symmetric(_band(dense, perm, 6))
    assert definite
    rhs = np.random.default_rng(0).standard_normal(80)
    np.testing.assert_allclose(dense @ factor.solve(rhs), rhs, atol=1e-10)


def test_not_finite_is_not_definite():
    dense, perm = _banded_matrix(30, 3, 8.0, 2)
    i, j = perm[4], perm[5]  # neighbours in the band
    dense[[i, j], [j, i]] = np.nan
    assert factor_symmetric(_band(dense, perm, 3)) == (None, False)


@pytest.mark.parametrize("seed", range(4))
def test_indefinite_band_solves_by_pivoted_lu(seed):
    dense, perm = _banded_matrix(70, 5, 0.1, seed)
    assert np.linalg.eigvalsh(dense)[0] < 0
    rhs = np.random.default_rng(seed).standard_normal(70)
    d = solve_pivoted(_band(dense, perm, 5), rhs)
    np.testing.assert_allclose(d, np.linalg.solve(dense, rhs), rtol=1e-8, atol=1e-8)
    singular = np.zeros_like(dense)
    assert solve_pivoted(_band(singular, perm, 5), rhs) is None


@pytest.mark.parametrize("n", [50, 300])
def test_negative_curvature_of_a_band_is_that_of_its_matrix(n):
    """Small bands take the dense eigenvector, large ones the sparse LDL^T pivot: the same
    vectors as for the matrix stored densely or sparsely."""
    dense, perm = _banded_matrix(n, 4, 0.2, 5)
    band = _band(dense, perm, 4)
    stored = dense if n <= 250 else csc_matrix(dense)
    v = negative_curvature_direction(band)
    assert v @ (dense @ v) < 0
    np.testing.assert_allclose(v, negative_curvature_direction(stored), rtol=1e-12, atol=1e-12)
    definite, _ = _banded_matrix(n, 4, 20.0, 5)
    assert negative_curvature_direction(_band(definite, perm, 4)) is None


def _scan(H, mu, growth, max_tries):
    """The first definite shift by trying k = 1, 2, ... in turn."""
    for k in range(1, max_tries + 1):
        if factor_symmetric(shifted(H, mu))[1]:
            return k
        mu *= growth
    return max_tries


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("growth", [4.0, 10.0])
def test_searched_shift_is_the_first_definite_one(seed, growth):
    for mu in (1e-6, 1e-3, 0.1, 3.0):
        dense, perm = _banded_matrix(40, 4, -1.0, seed)
        H = _band(dense, perm, 4)
        k, factor = first_definite_shift(H, mu, growth, 12)
        assert k == _scan(H, mu, growth, 12)
        if factor is not None:
            rhs = np.ones(40)
            shift = mu * growth ** (k - 1)
            np.testing.assert_allclose(
                (dense + shift * np.eye(40)) @ factor.solve(rhs), rhs, atol=1e-8
            )
    k, factor = first_definite_shift(H, 1e-12, 1.5, 3)
    assert (k, factor) == (3, None)


def test_a_small_shift_is_found_in_few_factorisations(monkeypatch):
    """Galloping from the smallest shift: the k-th shift after about 2 log2(k) + 1 Cholesky
    factorisations (k = 1: one; a bisection over all 12 shifts needs four or five)."""
    dense, perm = _banded_matrix(40, 4, -1.0, 0)
    H = _band(dense, perm, 4)
    lowest = np.linalg.eigvalsh(dense)[0]
    calls = []
    original = SymmetricBand.cholesky
    monkeypatch.setattr(
        SymmetricBand, "cholesky", lambda M, shift=0.0: calls.append(1) or original(M, shift)
    )
    for k, expected_calls in ((1, 1), (2, 2), (3, 4), (5, 6)):
        calls.clear()
        mu = -lowest * 10.0 ** (1.5 - k)  # mu_k = 10^(k-1) mu is the first above -lowest
        assert first_definite_shift(H, mu, 10.0, 12)[0] == k
        assert len(calls) == expected_calls


@pytest.mark.parametrize("n", [50, 300, 900])
@pytest.mark.parametrize("storage", ["band", "sparse"])
def test_lowest_mode_is_the_smallest_eigenpair(n, storage):
    """Dense LAPACK for small systems, shift-invert Lanczos above: the smallest eigenvalue and
    its eigenvector, the same on every call (fixed start vector); None when definite."""
    dense, perm = _banded_matrix(n, 4, 0.2, 7)
    H = _band(dense, perm, 4) if storage == "band" else csc_matrix(dense)
    values, vectors = np.linalg.eigh(dense)
    value, vector = lowest_mode(H)
    assert value == pytest.approx(values[0], rel=1e-8)
    assert abs(vector @ vectors[:, 0]) == pytest.approx(1.0, abs=1e-8)
    np.testing.assert_array_equal(lowest_mode(H)[1], vector)
    definite, _ = _banded_matrix(n, 4, 20.0, 7)
    stored = _band(definite, perm, 4) if storage == "band" else csc_matrix(definite)
    assert lowest_mode(stored) is None


def test_lowest_mode_of_a_close_pair_far_below_the_first_shift(monkeypatch):
    """Two lowest eigenvalues 3e-4 apart, far below the first shift tried (0.49: 1e-6 of the
    mean |diagonal|): the galloping bracket (5e2, 5e6] is narrowed to (5e3, 5e4] before Lanczos
    runs, which then needs about 30 solves (from 5e6: 160 here, 1600 on the semi-ellipsoid's
    saddle) and finds the smallest eigenvalue and its eigenvector."""
    n, bandwidth = 300, 3
    rng = np.random.default_rng(3)
    diagonal = np.geomspace(1e3, 4e6, n)
    diagonal[[17, 211]] = -2e4, -2e4 * (1.0 - 3e-4)
    b = np.diag(diagonal)
    for k in range(1, bandwidth + 1):
        values = rng.standard_normal(n - k)
        b += np.diag(values, -k) + np.diag(values, k)
    perm = np.arange(n)
    H = _band(b, perm, bandwidth)
    values, vectors = np.linalg.eigh(b)
    solves = []
    original = BandCholesky.solve
    monkeypatch.setattr(BandCholesky, "solve", lambda F, rhs: solves.append(1) or original(F, rhs))
    value, vector = lowest_mode(H)
    assert value == pytest.approx(values[0], rel=1e-10)
    assert abs(vector @ vectors[:, 0]) == pytest.approx(1.0, abs=1e-10)
    assert len(solves) < 60

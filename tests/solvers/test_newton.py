"""Newton building blocks: the LDL^T definiteness test, negative curvature, minimisation from a
saddle, and whole forward solves with band and with dense or sparse systems."""

import numpy as np
import pytest
from scipy.sparse import csc_matrix, diags
from scipy.sparse import random as sparse_random

import gridshell.solvers.assembly as assembly
from gridshell.design.design import paper_design
from gridshell.simulation.simulate import SimulationSettings, simulate
from gridshell.solvers.linalg import factor_symmetric, negative_curvature_direction
from gridshell.solvers.newton import NewtonSettings, minimise


def _symmetric(n, shift, seed):
    a = sparse_random(n, n, density=0.05, random_state=seed)
    return csc_matrix(a + a.T + diags(np.full(n, shift)))


@pytest.mark.parametrize("seed", range(6))
def test_factorisation_detects_definiteness(seed):
    for shift in (-1.0, 0.5, 3.0, 10.0):
        H = _symmetric(60, shift, seed)
        _, definite = factor_symmetric(H)
        assert definite == bool(np.linalg.eigvalsh(H.toarray())[0] > 0)


@pytest.mark.parametrize("seed", range(4))
def test_negative_curvature_direction(seed):
    H = _symmetric(80, 0.2, seed)
    if np.linalg.eigvalsh(H.toarray())[0] > 0:
        pytest.skip("matrix happened to be positive definite")
    v = negative_curvature_direction(H)
    assert v @ (H @ v) < 0
    assert negative_curvature_direction(_symmetric(80, 50.0, seed)) is None


def test_minimise_leaves_a_saddle():
    """E = (x² - 1)² + y²: from next to the saddle at the origin, the saddle-escaping step must
    reach a minimum x = ±1 (plain Newton heads for the saddle)."""

    def objective(q, want_hessian):
        x, y = q
        e = (x * x - 1) ** 2 + y * y
        g = np.array([4 * x * (x * x - 1), 2 * y])
        h = csc_matrix(np.diag([12 * x * x - 4, 2.0])) if want_hessian else None
        return e, g, h

    result = minimise(
        objective, np.array([1e-3, 0.5]), NewtonSettings(force_tol=1e-10, escape_saddles=True)
    )
    assert result.converged
    assert np.allclose(np.abs(result.q), [1.0, 0.0], atol=1e-8)
    assert result.shifted > 0


@pytest.mark.parametrize(
    ("target", "symmetry"),
    [("hemisphere", "auto"), ("gaussian", "none"), ("semi-ellipsoid", "auto")],
)
def test_band_newton_reaches_the_equilibrium_of_dense_and_sparse_newton(
    target, symmetry, monkeypatch
):
    """The same forward solve with Newton's systems as bands and, with the band disabled, as
    the dense or sparse matrices (symmetry-reduced ones are dense, all free DOFs sparse); the
    semi-ellipsoid also leaves an unstable equilibrium along negative curvature."""
    settings = SimulationSettings(nodes_per_cell=4, symmetry=symmetry)
    design = paper_design(target)
    band = simulate(design, settings)
    monkeypatch.setattr(assembly, "BAND_WORK_LIMIT", 0.0)
    matrix = simulate(design, settings)
    assert band.converged and matrix.converged
    assert band.stability.stable == matrix.stability.stable
    np.testing.assert_allclose(band.positions, matrix.positions, rtol=0, atol=1e-10)

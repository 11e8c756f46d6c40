"""Stretching energy: finite-difference, invariance and batching checks."""

from functools import partial

import numpy as np
import pytest

from gridshell.mechanics.energies.stretching import axial_strain, stretch_batch, stretch_element

EA = 3.7e4


def _unit(v):
    return v / np.linalg.norm(v)


def _random_edge(rng, ratio):
    """Edge of a random rest length, stretched by ``ratio`` in a random direction."""
    rest = rng.uniform(0.3, 2.0)
    x0 = rng.normal(size=3)
    x1 = x0 + ratio * rest * _unit(rng.normal(size=3))
    return x0, x1, rest


def _energy(y, rest):
    return stretch_element(y[:3], y[3:], rest, EA)[0]


def _grad(y, rest):
    return stretch_element(y[:3], y[3:], rest, EA)[1]


def _central_difference(fun, y, h):
    return np.array([(fun(y + h * e) - fun(y - h * e)) / (2 * h) for e in np.eye(y.size)])


def _rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


RATIOS = np.concatenate([np.linspace(0.2, 0.95, 6), np.linspace(1.05, 3.0, 6)])


@pytest.mark.parametrize("ratio", RATIOS)
def test_gradient_and_hessian_match_finite_differences(ratio):
    rng = np.random.default_rng(int(ratio * 1000))
    for _ in range(5):
        x0, x1, rest = _random_edge(rng, ratio)
        y = np.concatenate([x0, x1])
        energy, grad, hess = stretch_element(x0, x1, rest, EA)
        h = 1e-6 * rest
        assert energy == pytest.approx(0.5 * EA * (ratio - 1) ** 2 * rest, rel=1e-12)
        assert _rel(_central_difference(partial(_energy, rest=rest), y, h), grad) < 1e-6
        assert _rel(_central_difference(partial(_grad, rest=rest), y, h), hess) < 1e-6


def test_hessian_is_exact_on_edge_vector_and_indefinite_in_compression():
    rest, length = 1.0, 0.5
    t = _unit(np.array([1.0, 2.0, -0.5]))
    _, _, hess = stretch_element(np.zeros(3), length * t, rest, EA)
    expected = EA * ((1 / rest - 1 / length) * np.eye(3) + np.outer(t, t) / length)
    np.testing.assert_allclose(hess[3:, 3:], expected, rtol=1e-12)
    np.testing.assert_allclose(hess[:3, 3:], -expected, rtol=1e-12)
    assert np.linalg.eigvalsh(hess).min() < 0


def test_symmetry_and_invariances():
    rng = np.random.default_rng(1)
    x0, x1, rest = _random_edge(rng, 1.4)
    energy, grad, hess = stretch_element(x0, x1, rest, EA)
    np.testing.assert_allclose(hess, hess.T, rtol=0, atol=1e-12 * np.abs(hess).max())
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    shift = rng.normal(size=3)
    moved = stretch_element(q @ x0 + shift, q @ x1 + shift, rest, EA)[0]
    assert moved == pytest.approx(energy, rel=1e-12)
    g = grad.reshape(2, 3)
    scale = np.abs(g).max()
    np.testing.assert_allclose(g.sum(axis=0), 0, atol=1e-12 * scale)
    torque = np.cross(x0, g[0]) + np.cross(x1, g[1])
    np.testing.assert_allclose(torque, 0, atol=1e-12 * scale * np.abs([x0, x1]).max())


def test_rest_state_and_zero_length_edge_are_finite():
    energy, grad, hess = stretch_element(np.zeros(3), np.array([0.0, 0.0, 1.5]), 1.5, EA)
    assert energy == 0.0
    np.testing.assert_allclose(grad, 0, atol=1e-9)
    energy, grad, hess = stretch_element(np.ones(3), np.ones(3), 1.5, EA)
    assert energy == pytest.approx(0.5 * EA * 1.5)
    assert np.all(np.isfinite(grad)) and np.all(np.isfinite(hess))


def _random_rod(rng, n_nodes):
    X = np.cumsum(rng.normal(size=(n_nodes, 3)), axis=0)
    edges = np.stack([np.arange(n_nodes - 1), np.arange(1, n_nodes)], axis=1).astype(np.int64)
    rest = rng.uniform(0.5, 2.0, size=n_nodes - 1)
    stiffness = rng.uniform(1e3, 1e5, size=n_nodes - 1)
    return X, edges, rest, stiffness


def test_batch_equals_elements():
    rng = np.random.default_rng(2)
    X, edges, rest, stiffness = _random_rod(rng, 12)
    energy, grads, hessians = stretch_batch(X, edges, rest, stiffness, True)
    total = 0.0
    for k, (i, j) in enumerate(edges):
        e, g, h = stretch_element(X[i], X[j], rest[k], stiffness[k])
        total += e
        np.testing.assert_array_equal(grads[k], g)
        np.testing.assert_array_equal(hessians[k], h)
    assert energy == pytest.approx(total, rel=1e-14)
    energy2, grads2, hessians2 = stretch_batch(X, edges, rest, stiffness, False)
    assert energy2 == energy
    np.testing.assert_array_equal(grads2, grads)
    assert hessians2.shape == (0, 6, 6)


def test_batch_rejects_bad_input():
    rng = np.random.default_rng(3)
    X, edges, rest, stiffness = _random_rod(rng, 5)
    with pytest.raises(ValueError):
        stretch_batch(X, edges, rest[:-1], stiffness, False)
    with pytest.raises(IndexError):
        stretch_batch(X, edges + 1, rest, stiffness, False)
    with pytest.raises(ValueError):
        stretch_batch(X, edges, np.zeros_like(rest), stiffness, False)


def test_axial_strain():
    rng = np.random.default_rng(4)
    X, edges, rest, _ = _random_rod(rng, 7)
    lengths = np.array([np.linalg.norm(X[j] - X[i]) for i, j in edges])
    np.testing.assert_allclose(axial_strain(X, edges, rest), lengths / rest - 1, rtol=1e-14)

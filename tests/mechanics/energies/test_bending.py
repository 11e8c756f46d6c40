"""Centreline bending energy: finite-difference, invariance, guard, batching and arc checks."""

import numpy as np
import pytest

from gridshell.mechanics.energies.bending import HAIRPIN_FLOOR, bend_batch, bend_element

EI = 2.3


def _unit(v):
    return v / np.linalg.norm(v)


def _perpendicular(rng, t):
    n = rng.normal(size=3)
    return _unit(n - (n @ t) * t)


def _rotate(v, axis, angle):
    """Rodrigues rotation of v about the unit vector axis."""
    return (
        v * np.cos(angle)
        + np.cross(axis, v) * np.sin(angle)
        + axis * (axis @ v) * (1 - np.cos(angle))
    )


def _triplet(rng, phi, ratios=None):
    """Random triplet with turning angle phi; edges are ratios x their random rest lengths.

    Returns (y, voronoi_length, length_scale) with y = [x0, x1, x2] flattened.
    """
    rest = rng.uniform(0.3, 2.0, size=2)
    ratios = rng.uniform(0.2, 3.0, size=2) if ratios is None else np.asarray(ratios)
    la, lb = rest * ratios
    t0 = _unit(rng.normal(size=3))
    t1 = _rotate(t0, _perpendicular(rng, t0), phi)
    x1 = rng.normal(size=3)
    y = np.concatenate([x1 - la * t0, x1, x1 + lb * t1])
    return y, 0.5 * rest.sum(), min(la, lb)


def _eval(y, lv):
    return bend_element(y[:3], y[3:6], y[6:], lv, EI)


def _central_difference(fun, y, h):
    return np.array([(fun(y + h * e) - fun(y - h * e)) / (2 * h) for e in np.eye(y.size)])


def _rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


def _check_derivatives(y, lv, scale, tol=1e-6):
    """Gradient vs central differences of E, Hessian vs central differences of the gradient."""
    energy, grad, hess = _eval(y, lv)
    h = 1e-6 * scale
    g_fd = _central_difference(lambda z: _eval(z, lv)[0], y, h)
    h_fd = _central_difference(lambda z: _eval(z, lv)[1], y, h)
    grad_scale = max(np.linalg.norm(grad), np.linalg.norm(hess) * scale)
    assert np.linalg.norm(g_fd - grad) <= tol * grad_scale
    assert _rel(h_fd, hess) <= tol
    return energy, grad, hess


def _kappa_b(y):
    e0, e1 = y[3:6] - y[:3], y[6:] - y[3:6]
    return 2 * np.cross(e0, e1) / (np.linalg.norm(e0) * np.linalg.norm(e1) + e0 @ e1)


@pytest.mark.parametrize("phi", np.geomspace(0.01, 2.5, 12))
def test_gradient_and_hessian_match_finite_differences(phi):
    rng = np.random.default_rng(int(phi * 1e4))
    for ratios in ([0.2, 0.2], [3.0, 3.0], [0.2, 3.0], None, None, None):
        y, lv, scale = _triplet(rng, phi, ratios)
        energy, grad, _hess = _check_derivatives(y, lv, scale)
        assert np.linalg.norm(grad) > 0
        assert energy == pytest.approx(0.5 * EI * np.sum(_kappa_b(y) ** 2) / lv, rel=1e-10)
        assert energy == pytest.approx(2 * EI * np.tan(phi / 2) ** 2 / lv, rel=1e-8)


def test_symmetry_and_invariances():
    rng = np.random.default_rng(5)
    for phi in (0.01, 0.4, 1.3, 2.5):
        y, lv, _ = _triplet(rng, phi)
        energy, grad, hess = _eval(y, lv)
        np.testing.assert_allclose(hess, hess.T, rtol=0, atol=1e-13 * np.abs(hess).max())
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        moved = (y.reshape(3, 3) @ q.T + rng.normal(size=3)).ravel()
        assert _eval(moved, lv)[0] == pytest.approx(energy, rel=1e-10)
        g = grad.reshape(3, 3)
        x = y.reshape(3, 3)
        scale = np.abs(g).max()
        np.testing.assert_allclose(g.sum(axis=0), 0, atol=1e-12 * scale)
        torque = np.cross(x, g).sum(axis=0)
        np.testing.assert_allclose(torque, 0, atol=1e-12 * scale * np.abs(x).max())


def test_equals_der_energy_with_parallel_transported_frames():
    """1/2 EI (kappa1^2 + kappa2^2)/lv with zero twist (eqs. 7, 10) equals the kernel energy."""
    rng = np.random.default_rng(6)
    for phi in (0.05, 0.7, 2.0):
        y, lv, _ = _triplet(rng, phi)
        t0, t1 = _unit(y[3:6] - y[:3]), _unit(y[6:] - y[3:6])
        m1_0 = _perpendicular(rng, t0)
        m1_1 = _rotate(m1_0, _unit(np.cross(t0, t1)), phi)
        m2_0, m2_1 = np.cross(t0, m1_0), np.cross(t1, m1_1)
        kb = _kappa_b(y)
        kappa1 = 0.5 * (m2_0 + m2_1) @ kb
        kappa2 = -0.5 * (m1_0 + m1_1) @ kb
        expected = 0.5 * EI * (kappa1**2 + kappa2**2) / lv
        assert _eval(y, lv)[0] == pytest.approx(expected, rel=1e-10)


@pytest.mark.parametrize("phi", [0.0, 1e-8])
def test_nearly_straight(phi):
    rng = np.random.default_rng(7)
    y, lv, scale = _triplet(rng, phi, [1.3, 0.8])
    energy, _grad, hess = _check_derivatives(y, lv, scale)
    assert np.all(np.isfinite(hess))
    assert energy == pytest.approx(2 * EI * np.tan(phi / 2) ** 2 / lv, rel=1e-6, abs=1e-30)


def test_exactly_straight_has_zero_energy_and_gradient():
    y = np.array([0.0, 0, 0, 1.0, 0, 0, 2.5, 0, 0])
    energy, grad, hess = _eval(y, 1.0)
    assert energy == 0.0
    np.testing.assert_array_equal(grad, 0.0)
    assert np.all(np.isfinite(hess)) and np.linalg.norm(hess) > 0


@pytest.mark.parametrize("gap", [1e-9, 0.0])
def test_hairpin_is_finite_and_very_stiff(gap):
    rng = np.random.default_rng(8)
    y, lv, _ = _triplet(rng, np.pi - gap, [1.0, 1.0])
    energy, grad, hess = _eval(y, lv)
    assert np.all(np.isfinite([energy])) and np.all(np.isfinite(grad))
    assert np.all(np.isfinite(hess))
    assert energy > 1e6 * 2 * EI / lv


def test_hairpin_guard_is_smooth_and_monotone():
    """Energy keeps rising through the floor of 1 + cos(phi) and towards phi = pi."""
    rng = np.random.default_rng(9)
    phi_floor = np.arccos(HAIRPIN_FLOOR - 1)
    phis = (2.5, np.pi - 0.01, phi_floor - 1e-9, phi_floor + 1e-9, np.pi - 1e-4, np.pi)
    energies = []
    for phi in phis:
        y, _, scale = _triplet(rng, phi, [1.0, 1.0])
        energies.append(_eval(y, 1.0)[0])
        if phi in (np.pi - 0.01, np.pi - 1e-4):  # either side of the floor, away from it
            _check_derivatives(y, 1.0, scale)
    assert np.all(np.diff(energies) > 0)
    assert energies[3] == pytest.approx(energies[2], rel=1e-4)


def test_zero_length_edge_is_finite():
    y = np.array([0.3, 0.1, 0.0, 0.3, 0.1, 0.0, 1.0, 0.5, 0.2])
    energy, grad, hess = _eval(y, 0.7)
    assert np.isfinite(energy) and np.all(np.isfinite(grad)) and np.all(np.isfinite(hess))


def _arc(n_edges, radius, angle, closed=False):
    """Nodes and triplets of a circular arc (or full ring) with equal edges, at rest length."""
    if closed:
        s = np.linspace(0, 2 * np.pi, n_edges, endpoint=False)
    else:
        s = np.linspace(0, angle, n_edges + 1)
    X = radius * np.stack([np.cos(s), np.sin(s), np.zeros_like(s)], axis=1)
    n = len(s)
    mid = np.arange(n) if closed else np.arange(1, n - 1)
    triplets = np.stack([(mid - 1) % n, mid, (mid + 1) % n], axis=1).astype(np.int64)
    chord = np.linalg.norm(X[1] - X[0])
    return X, triplets, np.full(len(mid), chord)


def test_circular_arc_energy_converges():
    radius, angle = 0.8, 1.5
    exact = 0.5 * EI * radius * angle / radius**2
    errors = []
    for n_edges in (8, 16, 32, 64):
        X, triplets, lv = _arc(n_edges, radius, angle)
        energy = bend_batch(X, triplets, lv, np.full(len(lv), EI), False)[0]
        errors.append(abs(energy / exact - 1))
        assert errors[-1] <= 1.0 / n_edges
    assert np.all(np.diff(errors) < 0)

    ring_exact = 0.5 * EI * 2 * np.pi / radius
    for n_edges in (16, 64):
        X, triplets, lv = _arc(n_edges, radius, None, closed=True)
        energy = bend_batch(X, triplets, lv, np.full(len(lv), EI), False)[0]
        assert abs(energy / ring_exact - 1) <= (2 * np.pi / n_edges) ** 2 / 4


def _random_rod(rng, n_nodes):
    X = np.cumsum(rng.normal(size=(n_nodes, 3)), axis=0)
    mid = np.arange(1, n_nodes - 1)
    triplets = np.stack([mid - 1, mid, mid + 1], axis=1).astype(np.int64)
    lv = rng.uniform(0.5, 2.0, size=n_nodes - 2)
    stiffness = rng.uniform(0.5, 5.0, size=n_nodes - 2)
    return X, triplets, lv, stiffness


def test_batch_equals_elements():
    rng = np.random.default_rng(10)
    X, triplets, lv, stiffness = _random_rod(rng, 12)
    energy, grads, hessians = bend_batch(X, triplets, lv, stiffness, True)
    total = 0.0
    for k, (i, j, m) in enumerate(triplets):
        e, g, h = bend_element(X[i], X[j], X[m], lv[k], stiffness[k])
        total += e
        np.testing.assert_array_equal(grads[k], g)
        np.testing.assert_array_equal(hessians[k], h)
    assert energy == pytest.approx(total, rel=1e-14)
    energy2, grads2, hessians2 = bend_batch(X, triplets, lv, stiffness, False)
    assert energy2 == energy
    np.testing.assert_array_equal(grads2, grads)
    assert hessians2.shape == (0, 9, 9)


def test_batch_rejects_bad_input():
    rng = np.random.default_rng(11)
    X, triplets, lv, stiffness = _random_rod(rng, 6)
    with pytest.raises(ValueError):
        bend_batch(X, triplets, lv, stiffness[:-1], False)
    with pytest.raises(IndexError):
        bend_batch(X, triplets + 2, lv, stiffness, False)
    with pytest.raises(ValueError):
        bend_batch(X, triplets, -lv, stiffness, False)

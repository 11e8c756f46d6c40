"""Frames, parallel transport, curvature binormal and reference twist of discrete elastic rods."""

import numpy as np
import pytest

from gridshell.mechanics.energies.frames import (
    curvature_binormal,
    edge_tangents,
    initial_frames,
    material_frames,
    parallel_transport,
    perpendicular_unit,
    reference_twist,
    transport_frames,
)


def _unit(v):
    return v / np.linalg.norm(v)


def _rotate(v, axis, angle):
    """Rodrigues rotation of v about the unit axis by angle (reference implementation)."""
    return (
        v * np.cos(angle)
        + np.cross(axis, v) * np.sin(angle)
        + axis * (axis @ v) * (1.0 - np.cos(angle))
    )


@pytest.fixture
def rng():
    return np.random.default_rng(7)


@pytest.mark.parametrize("angle", [0.3, 1.7, 3.0])
def test_transport_is_the_minimal_rotation(rng, angle):
    t1 = _unit(rng.normal(size=3))
    axis = _unit(np.cross(t1, rng.normal(size=3)))
    t2 = _rotate(t1, axis, angle)
    v = rng.normal(size=3)
    out = parallel_transport(v, t1, t2)
    np.testing.assert_allclose(out, _rotate(v, axis, angle), atol=1e-14)
    np.testing.assert_allclose(parallel_transport(t1, t1, t2), t2, atol=1e-15)
    assert np.linalg.norm(out) == pytest.approx(np.linalg.norm(v), rel=1e-14)


def test_transport_identity_for_equal_tangents(rng):
    t = _unit(rng.normal(size=3))
    v = rng.normal(size=3)
    np.testing.assert_allclose(parallel_transport(v, t, t), v, rtol=0, atol=1e-15)


def test_transport_nearly_parallel(rng):
    t1 = _unit(rng.normal(size=3))
    axis = _unit(np.cross(t1, rng.normal(size=3)))
    t2 = _rotate(t1, axis, 1e-9)
    v = rng.normal(size=3)
    out = parallel_transport(v, t1, t2)
    assert np.all(np.isfinite(out))
    np.testing.assert_allclose(out, _rotate(v, axis, 1e-9), atol=1e-15)
    np.testing.assert_allclose(parallel_transport(t1, t1, t2), t2, atol=1e-15)


@pytest.mark.parametrize("gap", [0.0, 1e-9, 1e-4])
def test_transport_antiparallel(rng, gap):
    t1 = _unit(rng.normal(size=3))
    axis = _unit(np.cross(t1, rng.normal(size=3)))
    t2 = _rotate(t1, axis, np.pi - gap)
    a = _unit(np.cross(t1, rng.normal(size=3)))
    out = parallel_transport(a, t1, t2)
    assert np.all(np.isfinite(out))
    np.testing.assert_allclose(parallel_transport(t1, t1, t2), t2, atol=1e-15)
    assert np.linalg.norm(out) == pytest.approx(1.0, rel=1e-14)
    assert abs(out @ t2) < 1e-15
    if gap > 0.0:  # the rotation about t1 x t2 (axis known here to ~1e-16 / gap)
        np.testing.assert_allclose(out, _rotate(a, axis, np.pi - gap), atol=1e-15 / gap)


def test_transport_frames_keeps_orthonormal_right_handed(rng):
    m = 20
    T_old = np.array([_unit(rng.normal(size=3)) for _ in range(m)])
    T_new = np.array([_unit(rng.normal(size=3)) for _ in range(m)])
    A1 = np.array([perpendicular_unit(t) for t in T_old])
    A2 = np.cross(T_old, A1)
    B1, B2 = transport_frames(A1, A2, T_old, T_new)
    np.testing.assert_allclose(np.einsum("ij,ij->i", B1, T_new), 0.0, atol=1e-14)
    np.testing.assert_allclose(np.einsum("ij,ij->i", B1, B2), 0.0, atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(B1, axis=1), 1.0, atol=1e-14)
    np.testing.assert_allclose(np.cross(B1, B2), T_new, atol=1e-14)


def test_material_frames_rotate_by_theta(rng):
    t = np.array([_unit(rng.normal(size=3)) for _ in range(5)])
    A1 = np.array([perpendicular_unit(v) for v in t])
    A2 = np.cross(t, A1)
    theta = rng.uniform(-3, 3, 5)
    M1, M2 = material_frames(A1, A2, theta)
    np.testing.assert_allclose(np.einsum("ij,ij->i", M1, A1), np.cos(theta), atol=1e-15)
    np.testing.assert_allclose(np.einsum("ij,ij->i", M1, A2), np.sin(theta), atol=1e-15)
    np.testing.assert_allclose(np.cross(M1, M2), t, atol=1e-14)


@pytest.mark.parametrize("phi", [1e-6, 0.05, 1.0, 2.0, 3.0])
def test_curvature_binormal_magnitude_and_direction(rng, phi):
    t0 = _unit(rng.normal(size=3))
    axis = _unit(np.cross(t0, rng.normal(size=3)))
    e0, e1 = 0.7 * t0, 1.3 * _rotate(t0, axis, phi)
    kb = curvature_binormal(e0, e1)
    assert np.linalg.norm(kb) == pytest.approx(2.0 * np.tan(phi / 2.0), rel=1e-10)
    np.testing.assert_allclose(_unit(kb), axis, atol=1e-9)


def test_curvature_binormal_hairpin_is_finite(rng):
    t0 = _unit(rng.normal(size=3))
    np.testing.assert_array_equal(curvature_binormal(t0, -2.0 * t0), 0.0)
    axis = _unit(np.cross(t0, rng.normal(size=3)))
    for gap in (1e-12, 1e-5, 1e-3):  # 1 + cos(pi - gap) below the floor 1e-6
        kb = curvature_binormal(t0, 2.0 * _rotate(t0, axis, np.pi - gap))
        assert np.all(np.isfinite(kb))
        assert np.linalg.norm(kb) <= 2.0 * np.sin(gap) / 1e-6 * (1.0 + 1e-6) + 1e-9
    gap = 1e-2  # above the floor: exact
    kb = curvature_binormal(t0, 2.0 * _rotate(t0, axis, np.pi - gap))
    assert np.linalg.norm(kb) == pytest.approx(2.0 / np.tan(gap / 2.0), rel=1e-8)


def _polyline(points):
    X = np.asarray(points, dtype=float)
    n = len(X)
    edges = np.stack([np.arange(n - 1), np.arange(1, n)], axis=1)
    pairs = np.stack([np.arange(n - 2), np.arange(1, n - 1)], axis=1)
    return X, edges, pairs


def test_initial_frames_planar_curve_has_zero_reference_twist(rng):
    s = np.linspace(0.0, 5.0, 30)
    plane = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    X, edges, pairs = _polyline(np.stack([s, np.sin(2 * s), np.zeros_like(s)], 1) @ plane.T)
    A1, A2 = initial_frames(X, edges, pairs, np.array([0.0, 0.0, 1.0]))
    T = edge_tangents(X, edges)
    twist = reference_twist(A1, T, pairs, np.zeros(len(pairs)))
    np.testing.assert_allclose(twist, 0.0, atol=1e-13)
    np.testing.assert_allclose(np.cross(A1, A2), T, atol=1e-14)
    np.testing.assert_allclose(np.einsum("ij,ij->i", A1, T), 0.0, atol=1e-14)
    # space-parallel frames of a planar curve stay at a fixed angle to the plane normal
    normal = plane[:, 2]
    np.testing.assert_allclose(A1 @ normal, A1[0] @ normal, atol=1e-13)


def test_initial_frames_follow_up_direction_and_rods():
    X = np.array(
        [[0, 0, 0], [1, 0, 0], [2, 0.5, 0], [0, 1, 0], [0, 2, 0.3], [0, 3, 0.0]], dtype=float
    )
    edges = np.array([[0, 1], [1, 2], [3, 4], [4, 5]])
    pairs = np.array([[0, 1], [2, 3]])
    up = np.array([0.0, 0.0, 1.0])
    A1, _ = initial_frames(X, edges, pairs, up)
    np.testing.assert_allclose(A1[0], up, atol=1e-15)  # first edge of rod 1
    t3 = _unit(X[4] - X[3])
    np.testing.assert_allclose(A1[2], _unit(up - (up @ t3) * t3), atol=1e-15)  # rod 2
    twist = reference_twist(A1, edge_tangents(X, edges), pairs, np.zeros(2))
    np.testing.assert_allclose(twist, 0.0, atol=1e-14)


def test_reference_twist_measures_frame_rotation(rng):
    X, edges, pairs = _polyline([[0, 0, 0], [1, 0, 0], [1.5, 0.8, 0.4]])
    A1, _A2 = initial_frames(X, edges, pairs, rng.normal(size=3))
    T = edge_tangents(X, edges)
    A1[1] = _rotate(A1[1], T[1], 0.4)
    np.testing.assert_allclose(reference_twist(A1, T, pairs, np.zeros(1)), [0.4], atol=1e-14)


def test_reference_twist_increment_has_no_2pi_jump():
    """Rotating a bent stencil about its first tangent, with frames time-transported at each
    small step, accumulates reference twist psi (1 - cos phi) (holonomy of the cone swept by
    the second tangent) continuously past pi."""
    phi = np.pi / 2
    t0 = np.array([1.0, 0.0, 0.0])
    X, edges, pairs = _polyline([[0, 0, 0], t0, t0 + np.array([0.0, np.sin(phi), np.cos(phi)])])
    A1, A2 = initial_frames(X, edges, pairs, np.array([0.0, 0.0, 1.0]))
    T = edge_tangents(X, edges)
    twist = reference_twist(A1, T, pairs, np.zeros(1))
    total = 1.2 * np.pi
    steps = 240
    X0 = X.copy()
    history = [twist[0]]
    for k in range(1, steps + 1):
        psi = total * k / steps
        c, s = np.cos(psi), np.sin(psi)
        R = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
        X = X0 @ R.T
        T_new = edge_tangents(X, edges)
        A1, A2 = transport_frames(A1, A2, T, T_new)
        T = T_new
        twist = reference_twist(A1, T, pairs, twist)
        history.append(twist[0])
    steps_taken = np.abs(np.diff(history))
    assert steps_taken.max() < 2.0 * total / steps
    assert abs(history[-1]) == pytest.approx(total * (1.0 - np.cos(phi)), rel=1e-6)
    assert abs(history[-1]) > np.pi
    # the raw (wrapped) angle would have jumped by 2 pi
    raw = reference_twist(A1, T, pairs, np.zeros(1))[0]
    assert abs(raw - history[-1]) == pytest.approx(2.0 * np.pi, abs=1e-9)

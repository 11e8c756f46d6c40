"""Closest points on target patches: exact where known, else never worse than a dense sample."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from gridshell.surfaces import formula_target
from gridshell.surfaces.closest import closest_on_rim


def _dense_surface(t, n=500):
    """5e5 surface points, ρ = sin φ spacing (so caps are sampled evenly, ~1.6e-3 m apart)."""
    phi = np.linspace(0, np.pi / 2, n)
    ang = np.linspace(0, 2 * np.pi, 2 * n, endpoint=False)
    rho = np.sin(phi)[:, None]
    x, y = (t.a * rho * np.cos(ang)).ravel(), (t.b * rho * np.sin(ang)).ravel()
    return np.column_stack([x, y, t.height(x, y)])


def _test_points(t, n, seed):
    """Points above, below the surface (above ground), outside the rim and underground."""
    rng = np.random.default_rng(seed)
    rho, ang = np.sqrt(rng.uniform(0, 1, n)), rng.uniform(0, 2 * np.pi, n)
    x, y = t.a * rho * np.cos(ang), t.b * rho * np.sin(ang)
    z = t.height(x, y)
    above = np.column_stack([x, y, z + rng.uniform(0, 0.5, n)])
    under = np.column_stack([x, y, z * rng.uniform(0, 1, n)])
    far = np.column_stack([1.6 * x / rho, 1.6 * y / rho, rng.uniform(-0.2, 0.6, n)])
    ground = np.column_stack([1.3 * x, 1.3 * y, -rng.uniform(0, 0.3, n)])
    special_points = np.array([[0, 0, 0], [0, 0, -0.01], [0, 0, 2.0], [t.a, 0, 0], [0, t.b, -0.1]])
    return np.vstack([above, under, far, ground, special_points])


def test_hemisphere_closest_points_are_exact(targets):
    t = targets["hemisphere"]
    r = t.params["r_F"]
    p = _test_points(t, 300, 6)
    q, d = t.closest_points(p)
    norm, rho = np.linalg.norm(p, axis=1), np.hypot(p[:, 0], p[:, 1])
    expected = np.where(p[:, 2] >= 0, np.abs(norm - r), np.hypot(rho - r, p[:, 2]))
    np.testing.assert_allclose(d, expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(d, np.linalg.norm(p - q, axis=1), rtol=1e-14, atol=1e-15)
    assert np.max(np.abs(t.residual(q))) < 1e-14 and np.min(q[:, 2]) >= 0.0


@pytest.mark.parametrize("name", ["paraboloid", "gaussian", "semi-ellipsoid", "formula"])
def test_closest_points_match_brute_force(targets, name):
    t = targets[name]
    samples = _dense_surface(t)
    p = _test_points(t, 150, 7)
    q, d = t.closest_points(p)
    brute = cKDTree(samples, balanced_tree=False, compact_nodes=False).query(p)[0]
    assert np.all(d <= brute + 1e-12)  # never worse than any sampled surface point
    assert np.max(brute - d) < 3e-3  # within the sample spacing
    np.testing.assert_allclose(d, np.linalg.norm(p - q, axis=1), rtol=1e-14, atol=1e-15)
    assert np.max(np.abs(t.residual(q))) < 1e-12
    assert np.all(t.inside(q[:, 0] * (1 - 1e-12), q[:, 1] * (1 - 1e-12)))
    assert np.min(q[:, 2]) > -1e-15


def test_cap_formula_agrees_with_exact_semi_ellipsoid(targets):
    # Generic chart Newton on a formula with vertical tangents vs the exact projection.
    ellipsoid = targets["semi-ellipsoid"]
    cap = formula_target("cap", "0.2*sqrt(1 - x**2/0.25 - y**2/0.09)", ellipsoid.a, ellipsoid.b)
    p = _test_points(cap, 300, 8)
    d_formula = cap.closest_points(p)[1]
    d_exact = ellipsoid.closest_points(p)[1]
    np.testing.assert_allclose(d_formula, d_exact, rtol=1e-10, atol=1e-12)


def test_rim_of_a_circle_is_the_radial_projection():
    rng = np.random.default_rng(9)
    p = rng.uniform(-1.0, 1.0, (50, 3))
    q = closest_on_rim(p, (0.5, 0.5))
    rho = np.hypot(p[:, 0], p[:, 1])[:, None]
    np.testing.assert_allclose(q[:, :2], 0.5 * p[:, :2] / rho, rtol=1e-12)
    assert np.all(q[:, 2] == 0.0)


def test_closest_points_validate_shape(targets):
    with pytest.raises(ValueError, match=r"shape \(N, 3\)"):
        targets["hemisphere"].closest_points(np.zeros((4, 2)))

"""Closest points on target patches: exact where known, else never worse than a dense sample."""

import mpmath
import numpy as np
import pytest
from scipy.spatial import cKDTree

from gridshell.surfaces import formula_target
from gridshell.surfaces.closest import (
    closest_on_rim,
    closest_on_semi_ellipsoid,
    distances,
    nearer_of,
)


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


def _ellipsoid_distance_mp(point, axes) -> float:
    """Distance from ``point`` to the ellipsoid with semi-axes ``axes`` (distinct smallest
    axis) in 40-digit arithmetic: bisection on Eberly's secular equation, or his closed form
    for a point in the central section with no component along the smallest axis."""
    mpmath.mp.dps = 40
    e = [mpmath.mpf(float(a)) for a in axes]
    y = [abs(mpmath.mpf(float(c))) for c in point]
    dims, k = range(len(e)), int(np.argmin(axes))
    w = [e[i] * y[i] for i in dims]
    shift = [e[i] ** 2 - e[k] ** 2 for i in dims]
    q = [0 if i == k else e[i] ** 2 * y[i] / shift[i] for i in dims]
    rest = 1 - sum((q[i] / e[i]) ** 2 for i in dims)
    if y[k] == 0 and rest >= 0:
        q[k] = e[k] * mpmath.sqrt(rest)
    else:
        lo = max([w[i] - shift[i] for i in dims] + [mpmath.mpf(0)])
        hi = mpmath.sqrt(sum(wi**2 for wi in w))
        for _ in range(200):
            mid = (lo + hi) / 2
            total = sum((w[i] / (mid + shift[i])) ** 2 for i in dims if w[i] != 0)
            lo, hi = (mid, hi) if total > 1 else (lo, mid)
        s = (lo + hi) / 2
        q = [0 if w[i] == 0 else e[i] ** 2 * y[i] / (s + shift[i]) for i in dims]
    return float(mpmath.sqrt(sum((y[i] - q[i]) ** 2 for i in dims)))


def _awkward_points(dim: int, n: int, seed: int) -> np.ndarray:
    """Points from 1e-6 m to 1 km away, some on coordinate planes (none at the centre)."""
    rng = np.random.default_rng(seed)
    p = rng.normal(0.0, 1.0, (n, dim)) * rng.choice([1e-6, 1e-3, 1.0, 1e3], (n, 1))
    p[np.arange(0, n, 4), rng.integers(0, dim, len(range(0, n, 4)))] = 0.0
    return p


def _distances(p: np.ndarray, axes) -> np.ndarray:
    """Distances (m) to the rim ellipse (2 axes) or to the upper semi-ellipsoid (3, z >= 0)."""
    points = np.column_stack([p, np.zeros(len(p))]) if len(axes) == 2 else p
    q = (
        closest_on_rim(points, axes)
        if len(axes) == 2
        else closest_on_semi_ellipsoid(p, axes, axes[:2])
    )
    return np.linalg.norm(points - q, axis=1)


@pytest.mark.parametrize(
    "axes", [(0.5, 0.3, 0.2), (0.2, 0.5, 0.4), (0.5, 0.3), (1.0, 1e-3), (0.6, 0.59999)]
)
def test_ellipse_and_ellipsoid_distances_are_exact(axes, monkeypatch):
    """Newton on the secular equation (rim, semi-ellipsoid) against 40-digit bisection, also
    with one Newton step only (the bisection safeguard then finishes)."""
    p = np.abs(_awkward_points(len(axes), 150, 10))
    expected = np.array([_ellipsoid_distance_mp(x, axes) for x in p])
    np.testing.assert_allclose(_distances(p, axes), expected, rtol=1e-14, atol=1e-15)
    monkeypatch.setattr("gridshell.surfaces.closest._SECULAR_NEWTON_STEPS", 1)
    np.testing.assert_allclose(_distances(p, axes), expected, rtol=1e-14, atol=1e-15)


def test_rim_of_a_circle_keeps_the_direction_of_tiny_offsets():
    p = np.array([[1e-300, 0.0, 0.0], [0.0, -1e-300, 0.0], [0.0, 0.0, 0.0], [3e-170, 4e-170, 1.0]])
    q = closest_on_rim(p, (0.5, 0.5))
    np.testing.assert_allclose(
        q, [[0.5, 0, 0], [0, -0.5, 0], [0.5, 0, 0], [0.3, 0.4, 0]], atol=1e-15
    )
    q = closest_on_rim(p, (0.3, 0.5))
    np.testing.assert_allclose(q[:3, :2], [[0.3, 0], [0.3, 0], [0.3, 0]], atol=1e-15)  # minor axis


@pytest.mark.parametrize("name", ["paraboloid", "gaussian", "formula"])
def test_points_near_the_surface_seeded_straight_below_find_the_sampled_seeds_minimum(
    targets, name, monkeypatch
):
    """Near points (heights up to the bound) start from the surface point over them, moved
    along its tangent plane; from the nearest sample point (the seed of far points) they reach
    the same closest point."""
    t = targets[name]
    rng = np.random.default_rng(11)
    rho, ang = np.sqrt(rng.uniform(0, 0.98, 400)), rng.uniform(0, 2 * np.pi, 400)
    x, y = t.a * rho * np.cos(ang), t.b * rho * np.sin(ang)
    projector = t._chart_projector
    lift = projector._near * rng.uniform(-1.0, 1.0, 400)  # all near, up to the bound
    p = np.column_stack([x, y, t.height(x, y) + lift])
    q, d = t.closest_points(p)
    monkeypatch.setattr(projector, "_near", -1.0)  # every point seeded from the sample
    q_sampled, d_sampled = t.closest_points(p)
    np.testing.assert_allclose(d, d_sampled, rtol=0, atol=1e-13)
    np.testing.assert_allclose(q, q_sampled, rtol=0, atol=1e-9)


def test_points_on_the_rim_are_their_own_closest_points(targets):
    """Rod ends on the boundary ellipse: distance zero, no chart search (NaN from it)."""
    t = targets["formula"]
    ang = np.linspace(0.0, 2 * np.pi, 9)
    p = np.column_stack([t.a * np.cos(ang), t.b * np.sin(ang), np.zeros(9)])
    q, d = t.closest_points(p)
    np.testing.assert_allclose(q, p, atol=1e-15)
    assert np.all(d <= 1e-15)
    assert np.all(np.isnan(t._chart_projector.project(p, np.ones(9, dtype=bool))))


def test_nearer_of_two_candidates_second_wins_ties_and_nan_loses():
    p = np.zeros((3, 3))
    first = np.array([[1.0, 0, 0], [0, 2.0, 0], [0, 0, 3.0]])
    second = np.array([[0, 1.0, 0], [0, 0, 1.0], [np.nan, 0, 0]])
    to_first = distances(p, first)
    np.testing.assert_array_equal(to_first, np.linalg.norm(p - first, axis=1))
    points, dist = nearer_of(p, first, to_first, second)
    np.testing.assert_array_equal(points, [second[0], second[1], first[2]])
    np.testing.assert_array_equal(dist, [1.0, 1.0, 3.0])


def test_closest_on_the_circle_is_radial_and_the_centre_goes_to_the_x_axis():
    p = np.array([[3.0, 4.0, 7.0], [0.0, 0.0, 1.0], [-2.0, 0.0, 0.0]])
    np.testing.assert_allclose(
        closest_on_rim(p, (10.0, 10.0)), [[6.0, 8.0, 0.0], [10.0, 0.0, 0.0], [-10.0, 0.0, 0.0]]
    )

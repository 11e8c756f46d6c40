"""Target surfaces: construction checks, printed residuals, heights, integrals vs closed forms."""

import math
import pickle

import numpy as np
import pytest
from scipy import integrate, special

from gridshell.surfaces import (
    FormulaError,
    Target,
    formula_target,
    paper_target,
    target_from_config,
)
from gridshell.surfaces.targets import paper_parameters

R, H_P, A_G, SIGMA = 0.5, 0.25, 0.5, 0.3  # section 2
A_E, B_E, C_E = 0.5, 0.3, 0.2


def _half_ellipsoid_area(a, b, c):
    """Half the ellipsoid surface area, Legendre's formula (axes sorted p >= q >= s)."""
    p, q, s = sorted((a, b, c), reverse=True)
    phi = math.acos(s / p)
    m = p**2 * (q**2 - s**2) / (q**2 * (p**2 - s**2))
    full = 2 * math.pi * s**2 + 2 * math.pi * p * q / math.sin(phi) * (
        special.ellipeinc(phi, m) * math.sin(phi) ** 2
        + special.ellipkinc(phi, m) * math.cos(phi) ** 2
    )
    return full / 2


def _radial_integrals(f, df, r):
    """(area, volume) of a radially symmetric graph z = f(ρ) over ρ <= r by 1-D quad."""
    opts = dict(epsabs=0, epsrel=1e-13, limit=200)
    area = integrate.quad(lambda p: 2 * math.pi * p * math.sqrt(1 + df(p) ** 2), 0, r, **opts)[0]
    volume = integrate.quad(lambda p: 2 * math.pi * p * f(p), 0, r, **opts)[0]
    return area, volume


# -- construction ------------------------------------------------------------


def test_paper_parameters_are_the_papers(targets):
    assert targets["hemisphere"].params == {"r_F": R}
    assert targets["paraboloid"].params == {"r_F": R, "h_P": H_P}
    assert targets["gaussian"].params == {"r_F": R, "A_G": A_G, "sigma": SIGMA}
    assert targets["semi-ellipsoid"].params == {"a_E": A_E, "b_E": B_E, "c_E": C_E}
    assert (targets["semi-ellipsoid"].a, targets["semi-ellipsoid"].b) == (A_E, B_E)
    for name in ("hemisphere", "paraboloid", "gaussian"):
        assert (targets[name].a, targets[name].b) == (R, R)
        assert targets[name].kind == name and targets[name].formula is None


def test_symmetry_flag(targets):
    assert targets["hemisphere"].symmetric
    assert targets["paraboloid"].symmetric
    assert targets["gaussian"].symmetric
    assert not targets["semi-ellipsoid"].symmetric
    assert not targets["formula"].symmetric
    assert formula_target("c", "1 - x**2 - y**2", 1, 1).symmetric
    assert not formula_target("t", "(1 - x**2 - y**2)*(2 + x)", 1, 1).symmetric


def test_unknown_paper_target_is_rejected():
    with pytest.raises(
        ValueError, match=r"'cone'.*hemisphere, paraboloid, gaussian, semi-ellipsoid"
    ):
        paper_target("cone")


def test_paper_parameters_are_fresh_copies():
    paper_parameters("hemisphere")["r_F"] = 1.0
    assert paper_parameters("hemisphere") == {"r_F": R}
    assert paper_target("hemisphere").params == {"r_F": R}


def test_inconsistent_direct_construction_is_rejected():
    with pytest.raises(ValueError, match="do not match"):
        Target(name="h", a=0.4, b=0.5, params={"r_F": 0.5}, kind="hemisphere")
    with pytest.raises(ValueError, match="missing parameters"):
        Target(name="p", a=0.5, b=0.5, params={"r_F": 0.5}, kind="paraboloid")


# -- formula target validation -------------------------------------------------


def test_example_formula_is_rejected_as_target_because_not_zero_on_the_ellipse():
    # The cosine product vanishes on the rectangle |x| = 0.6, |y| = 0.4, not on the ellipse.
    example = "0.3*cos(pi*x/1.2)*cos(pi*y/0.8)"
    with pytest.raises(ValueError, match="not zero on the boundary") as info:
        formula_target("ex", example, 0.6, 0.4)
    assert repr(example) in str(info.value)


@pytest.mark.parametrize(
    "formula, problem",
    [
        ("-(1-x**2-y**2)", r"negative inside the boundary: f\(0, 0\) = -1"),
        ("1 - x**2/2", "not zero on the boundary ellipse"),
        ("0*x", "identically zero"),
        ("1/(1 - x**2 - y**2)", "not finite"),
    ],
)
def test_invalid_formula_surfaces_are_rejected(formula, problem):
    with pytest.raises(ValueError, match=problem) as info:
        formula_target("bad", formula, 1.0, 1.0)
    assert repr(formula) in str(info.value)


def test_bad_formula_syntax_raises_formula_error():
    with pytest.raises(FormulaError, match="bad height formula"):
        formula_target("bad", "__import__('os')", 1.0, 1.0)


def test_formula_target_height_and_gradient(targets):
    t = targets["formula"]
    rng = np.random.default_rng(3)
    x, y = rng.uniform(-0.4, 0.4, 30), rng.uniform(-0.25, 0.25, 30)
    expected = (
        0.3 * np.cos(np.pi * x / 1.2) * np.cos(np.pi * y / 0.8) * (1 - x**2 / 0.36 - y**2 / 0.16)
    )
    np.testing.assert_allclose(t.height(x, y), expected, rtol=1e-13)
    d = 1e-6
    fx, fy = t.height_gradient(x, y)
    np.testing.assert_allclose(fx, (t.height(x + d, y) - t.height(x - d, y)) / (2 * d), atol=1e-8)
    np.testing.assert_allclose(fy, (t.height(x, y + d) - t.height(x, y - d)) / (2 * d), atol=1e-8)
    np.testing.assert_allclose(
        t.residual(np.column_stack([x, y, expected + 0.01])), -0.01, atol=1e-14
    )


# -- residual, height, gradient ----------------------------------------------


def test_residuals_as_printed(targets):
    hand = {
        "hemisphere": ((0.1, 0.2, 0.3), 0.01 + 0.04 + 0.09 - 0.25),
        "paraboloid": ((0.1, 0.2, 0.1), 0.04 + 0.16 + 0.4 - 1.0),
        "gaussian": ((0.0, 0.0, 0.0), 0.5 - 0.5 * math.exp(-0.25 / 0.18)),
        "semi-ellipsoid": ((0.1, 0.1, 0.1), 0.01 / 0.25 + 0.01 / 0.09 + 0.01 / 0.04 - 1.0),
    }
    for name, (point, value) in hand.items():
        assert targets[name].residual(np.array([point]))[0] == pytest.approx(value, rel=1e-12)


def test_points_on_each_surface_have_zero_residual(targets):
    rng = np.random.default_rng(4)
    for t in targets.values():
        rho, ang = np.sqrt(rng.uniform(0, 1, 200)), rng.uniform(0, 2 * np.pi, 200)
        x, y = t.a * rho * np.cos(ang), t.b * rho * np.sin(ang)
        gamma = t.residual(np.column_stack([x, y, t.height(x, y)]))
        assert np.max(np.abs(gamma)) < 1e-12, t.name


def test_height_is_zero_outside_and_never_nan_on_the_rim(targets):
    ang = np.linspace(0, 2 * np.pi, 1001)
    for t in targets.values():
        rim = t.height(t.a * np.cos(ang), t.b * np.sin(ang))
        assert np.all(np.isfinite(rim)) and np.max(rim) < 1e-7, t.name
        assert np.all(t.height(1.01 * t.a * np.cos(ang), 1.01 * t.b * np.sin(ang)) == 0.0)
        assert not t.inside(1.01 * t.a, 0.0) and t.inside(0.99 * t.a, 0.0)
    h = targets["hemisphere"]
    assert h.height(np.zeros((2, 3)), 0.3).shape == (2, 3)
    assert h.height(0.3, 0.4) == pytest.approx(0.0, abs=1e-8)
    assert h.height(0.3, 0.0) == pytest.approx(0.4)


def test_gradients_match_finite_differences(targets):
    rng = np.random.default_rng(5)
    for t in targets.values():
        rho, ang = np.sqrt(rng.uniform(0, 0.8, 40)), rng.uniform(0, 2 * np.pi, 40)
        x, y = t.a * rho * np.cos(ang), t.b * rho * np.sin(ang)
        d = 1e-6
        fx, fy = t.height_gradient(x, y)
        np.testing.assert_allclose(
            fx, (t.height(x + d, y) - t.height(x - d, y)) / (2 * d), atol=1e-7
        )
        np.testing.assert_allclose(
            fy, (t.height(x, y + d) - t.height(x, y - d)) / (2 * d), atol=1e-7
        )
        gx, gy = t.height_gradient(2 * t.a, 0.0)
        assert gx == 0.0 and gy == 0.0


# -- integrals ---------------------------------------------------------------


def test_hemisphere_integrals(targets):
    t = targets["hemisphere"]
    assert t.area() == pytest.approx(2 * math.pi * R**2, rel=1e-9)
    assert t.volume() == pytest.approx(2 / 3 * math.pi * R**3, rel=1e-9)
    assert t.equivalent_radius() == pytest.approx(R, rel=1e-9)
    assert t.equivalent_radius("text") == pytest.approx(R, rel=1e-9)
    assert t.initial_footprint_semi_axes() == pytest.approx(
        (math.sqrt(2) * R, math.sqrt(2) * R), rel=1e-9
    )


def test_paraboloid_integrals(targets):
    t = targets["paraboloid"]
    area = math.pi * R**4 / (6 * H_P**2) * ((1 + 4 * H_P**2 / R**2) ** 1.5 - 1)
    assert t.area() == pytest.approx(area, rel=1e-9)
    assert t.volume() == pytest.approx(math.pi * R**2 * H_P / 2, rel=1e-9)


def test_gaussian_integrals_match_radial_quadrature(targets):
    t = targets["gaussian"]
    base = A_G * math.exp(-(R**2) / (2 * SIGMA**2))
    area, volume = _radial_integrals(
        lambda p: A_G * math.exp(-(p**2) / (2 * SIGMA**2)) - base,
        lambda p: -A_G * p / SIGMA**2 * math.exp(-(p**2) / (2 * SIGMA**2)),
        R,
    )
    assert t.area() == pytest.approx(area, rel=1e-9)
    assert t.volume() == pytest.approx(volume, rel=1e-9)


@pytest.mark.parametrize("axes", [(A_E, B_E, C_E), (0.3, 0.5, 0.4), (0.4, 0.25, 0.6)])
def test_semi_ellipsoid_integrals(axes):
    a, b, c = axes
    t = target_from_config("e", {"kind": "semi-ellipsoid", "a_E": a, "b_E": b, "c_E": c})
    assert t.area() == pytest.approx(_half_ellipsoid_area(a, b, c), rel=1e-9)
    assert t.volume() == pytest.approx(2 / 3 * math.pi * a * b * c, rel=1e-9)
    r_a, r_b = t.initial_footprint_semi_axes()
    assert r_a / r_b == pytest.approx(a / b, rel=1e-12)
    assert math.pi * r_a * r_b == pytest.approx(t.area(), rel=1e-12)  # eqs. (20a,b)


def test_equivalent_radius_readings(targets):
    for t in targets.values():
        v = t.volume()
        assert t.equivalent_radius("text") == pytest.approx(
            (3 * v / (2 * math.pi)) ** (1 / 3), rel=1e-12
        )
        assert t.equivalent_radius("printed") == pytest.approx(
            (1.5 * math.pi * v) ** (1 / 3), rel=1e-12
        )
        assert t.equivalent_radius("printed") > 1.5 * t.equivalent_radius("text")
    with pytest.raises(ValueError, match="reading"):
        targets["hemisphere"].equivalent_radius("eq21")


def test_targets_pickle(targets):
    p = np.array([[0.1, 0.05, 0.4], [0.2, -0.1, 0.0]])
    for t in targets.values():
        copy = pickle.loads(pickle.dumps(t))
        assert copy == t
        np.testing.assert_array_equal(copy.residual(p), t.residual(p))
        assert copy.area() == t.area()


def test_a_formula_residual_reads_the_ground_where_a_cap_has_no_value():
    """The rod ends sit on the boundary, where round-off can make a cap's radicand just
    negative, and beyond the rim it is negative: the residual reads f = 0 there."""
    cap = formula_target("cap", "0.25*sqrt(1 - x**2/0.25 - y**2/0.16)", 0.5, 0.4)
    angle = np.linspace(0.0, 2.0 * np.pi, 97)
    rim = np.stack([0.5 * np.cos(angle), 0.4 * np.sin(angle), np.full_like(angle, 0.01)], axis=1)
    np.testing.assert_allclose(cap.residual(rim), -0.01, atol=1e-8)
    np.testing.assert_array_equal(cap.residual(np.array([[0.6, 0.0, 0.02]])), [-0.02])

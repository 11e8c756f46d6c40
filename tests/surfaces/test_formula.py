"""Safe height-formula parsing: values, derivatives, symmetry and rejections."""

import pickle

import numpy as np
import pytest

from gridshell.surfaces.formula import FormulaError, parse_height_formula

EXAMPLE = "0.3*cos(pi*x/1.2)*cos(pi*y/0.8)"


def _example(x, y):
    return 0.3 * np.cos(np.pi * x / 1.2) * np.cos(np.pi * y / 0.8)


def test_example_values_match_numpy():
    h = parse_height_formula(EXAMPLE)
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-0.6, 0.6, 50), rng.uniform(-0.4, 0.4, 50)
    np.testing.assert_allclose(h.f(x, y), _example(x, y), rtol=1e-14, atol=1e-16)
    assert h.text == EXAMPLE


def test_derivatives_match_finite_differences():
    h = parse_height_formula(EXAMPLE)
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-0.6, 0.6, 20), rng.uniform(-0.4, 0.4, 20)
    d = 1e-5

    def fd_x(g):
        return (g(x + d, y) - g(x - d, y)) / (2 * d)

    def fd_y(g):
        return (g(x, y + d) - g(x, y - d)) / (2 * d)

    tol = dict(rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(h.f_x(x, y), fd_x(_example), **tol)
    np.testing.assert_allclose(h.f_y(x, y), fd_y(_example), **tol)
    np.testing.assert_allclose(h.f_xx(x, y), fd_x(h.f_x), **tol)
    np.testing.assert_allclose(h.f_xy(x, y), fd_y(h.f_x), **tol)
    np.testing.assert_allclose(h.f_yy(x, y), fd_y(h.f_y), **tol)


def test_a_removable_singularity_gets_its_limit_and_the_domain_keeps_its_nans():
    """The cosine bell's expression of f_x has 0/0 at the apex; a smooth height has the limits
    f_x = f_y = f_xy = 0, f_xx = f_yy = -0.3 k**2 there. Outside the domain of a sqrt the
    values stay NaN, and an infinite slope at its rim stays infinite."""
    bell = parse_height_formula("0.3*cos(k*sqrt(x**2 + y**2))", {"k": np.pi})
    x = np.array([0.0, 1e-3])
    for name, apex in (("f_x", 0.0), ("f_y", 0.0), ("f_xy", 0.0)):
        assert getattr(bell, name)(x, 0.0)[0] == pytest.approx(apex, abs=1e-9), name
    for name in ("f_xx", "f_yy"):
        values = getattr(bell, name)(x, 0.0)
        np.testing.assert_allclose(values, -0.3 * np.pi**2, rtol=1e-5, err_msg=name)
    cap = parse_height_formula("sqrt(1 - x**2 - y**2)")
    assert np.isnan(cap.f(2.0, 0.0)) and np.isnan(cap.f_x(2.0, 0.0))
    assert cap.f_x(1.0, 0.0) == -np.inf


def test_outputs_broadcast_including_constants():
    h = parse_height_formula("2 + 0*x")
    out = h.f(np.zeros((3, 4)), 1.0)
    assert out.shape == (3, 4) and np.all(out == 2.0)
    assert parse_height_formula("x**2").f_yy(np.ones(5), np.ones(5)).shape == (5,)
    assert parse_height_formula("x*y").f(np.ones((2, 1)), np.ones(3)).shape == (2, 3)


def test_constants_are_substituted():
    h = parse_height_formula("h*(1 - x**2/r**2)", {"h": 0.25, "r": 0.5})
    assert h.f(0.25, 0.0) == pytest.approx(0.25 * 0.75)
    assert parse_height_formula("pi + e").f(0, 0) == pytest.approx(np.pi + np.e)


def test_symmetry_check():
    assert parse_height_formula("exp(-(x**2 + y**2))").is_symmetric_xy()
    assert parse_height_formula("cos(x)*cos(y)").is_symmetric_xy()
    assert not parse_height_formula(EXAMPLE).is_symmetric_xy()
    assert not parse_height_formula("x + 2*y").is_symmetric_xy()


def test_pickle_round_trip_keeps_callables():
    h = pickle.loads(pickle.dumps(parse_height_formula(EXAMPLE)))
    assert h.f_x(0.1, 0.2) == pytest.approx(parse_height_formula(EXAMPLE).f_x(0.1, 0.2))


@pytest.mark.parametrize(
    "text, problem",
    [
        ("__import__('os')", "unknown function '__import__'"),
        ("__import__('os').system('echo hacked')", "not of Attribute"),
        ("x.__class__", "unsupported syntax (Attribute)"),
        ("(lambda: 1)()", "only calls of named functions are allowed (not of Lambda)"),
        ("foo(x)", "unknown function 'foo'"),
        ("x +", "syntax error"),
        ("", "empty formula"),
        ("   ", "empty formula"),
        ('"abc"', "not a real number"),
        ("z", "unknown name 'z'"),
        ("x[0]", "Subscript"),
        ("[x for x in y]", "ListComp"),
        ("sin(x=1)", "keyword arguments"),
        ("sqrt(x, y)", "takes 1 argument"),
        ("atan2(x)", "takes 2 argument"),
        ("sqrt", "without a call"),
        ("x % 2", "Mod"),
        ("x if y else 1", "IfExp"),
        ("True", "not a real number"),
        ("1j", "not a real number"),
        ("1e999", "not finite"),
        ("1/0", "non-finite"),
        ("log(0)", "non-finite"),
        ("10.0**400", "non-finite"),
        ("9**9**9", "too large"),
        ("sqrt(-1)", "not real-valued"),
        ("-" * 1500 + "x", "nested too deeply"),
    ],
)
def test_bad_formulas_are_rejected_with_quoted_text(text, problem):
    with pytest.raises(FormulaError) as info:
        parse_height_formula(text)
    message = str(info.value)
    assert message.startswith(f"bad height formula {text[:40]!r}"[:-1])
    assert problem in message
    assert isinstance(info.value, ValueError)


def test_unknown_function_message_lists_allowed_functions():
    with pytest.raises(FormulaError, match=r"allowed: sqrt, exp, log"):
        parse_height_formula("__import__('os')")


@pytest.mark.parametrize(
    "constants, problem",
    [
        ({"x": 1.0}, "reserved"),
        ({"sqrt": 1.0}, "reserved"),
        ({"h": float("nan")}, "not a finite number"),
        ({"h": float("inf")}, "not a finite number"),
        ({"h": "2"}, "not a finite number"),
        ({"2h": 1.0}, "not an identifier"),
    ],
)
def test_bad_constants_are_rejected(constants, problem):
    with pytest.raises(FormulaError, match=problem):
        parse_height_formula("x", constants)


def test_non_string_formula_is_rejected():
    with pytest.raises(FormulaError, match="must be a string"):
        parse_height_formula(1.0)

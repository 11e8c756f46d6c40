"""Targets from config mappings: kinds with overrides, formulas, and errors that name the key."""

import pytest

from gridshell.surfaces import Target, target_from_config

R, A_E = 0.5, 0.5  # section 2: r_F and a_E
DOME_FORMULA = "1 - x**2/0.36 - y**2/0.16"


def test_config_accepts_kind_overrides_and_formulas():
    t = target_from_config("dome", {"kind": "hemisphere", "r_F": 0.6})
    assert (t.name, t.kind, t.a, t.b, t.params) == ("dome", "hemisphere", 0.6, 0.6, {"r_F": 0.6})
    t = target_from_config("p", {"kind": "paraboloid", "params": {"h_P": 0.3}})
    assert t.params == {"r_F": R, "h_P": 0.3}
    t = target_from_config("e", {"kind": "semi-ellipsoid", "b_E": 0.35})
    assert (t.a, t.b) == (A_E, 0.35)
    t = target_from_config("f", {"formula": DOME_FORMULA, "a": 0.6, "b": 0.4})
    assert (t.kind, t.formula, t.a, t.b) == ("formula", DOME_FORMULA, 0.6, 0.4)
    expected = Target(name="h", a=R, b=R, params={"r_F": R}, kind="hemisphere")
    assert target_from_config("h", {"kind": "hemisphere"}) == expected


@pytest.mark.parametrize(
    "spec, problem",
    [
        ({"kind": "hemisphere", "h_P": 1.0}, r"unknown keys \['h_P'\]"),
        ({"kind": "hemisphere", "params": {"radius": 1.0}}, r"unknown keys \['radius'\]"),
        ({"kind": "cone"}, "unknown kind 'cone'"),
        ({"formula": "1 - x**2 - y**2", "a": 1.0}, r"missing keys \['b'\]"),
        ({"formula": "1 - x**2 - y**2", "a": 1.0, "b": 1.0, "c": 2}, r"unknown keys \['c'\]"),
        ({"formula": "1 - x**2 - y**2", "a": 1.0, "b": -1.0}, "b must be positive"),
        ({"formula": "1 - x**2 - y**2", "a": 0, "b": 1.0}, "a must be positive"),
        ({"kind": "hemisphere", "r_F": -0.5}, "r_F must be positive"),
        ({"kind": "hemisphere", "r_F": float("nan")}, "r_F must be a finite number"),
        ({}, "needs 'kind'"),
    ],
)
def test_config_errors_name_the_problem(spec, problem):
    with pytest.raises(ValueError, match=problem):
        target_from_config("bad", spec)


def test_config_must_be_a_mapping():
    with pytest.raises(ValueError, match="mapping"):
        target_from_config("bad", ["hemisphere"])

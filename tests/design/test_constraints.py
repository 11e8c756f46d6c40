"""GC1-GC7 and reachability: each violation alone, reported by name."""

import dataclasses

import numpy as np
import pytest

from gridshell.design.constraints import ConstraintSettings, check_constraints, check_gc7
from gridshell.design.design import Design, paper_design
from gridshell.design.initial_guess import initial_genes
from gridshell.surfaces import paper_target


def _quarter(name):
    return paper_design(name).quarter


def _modified(quarter, **arrays):
    changed = {k: np.array(getattr(quarter, k), dtype=float) for k in arrays}
    for k, (index, value) in arrays.items():
        changed[k][index] = value
    return dataclasses.replace(quarter, **changed)


@pytest.mark.parametrize("name", ["hemisphere", "paraboloid", "gaussian", "semi-ellipsoid"])
def test_table2_designs_satisfy_gc1_to_gc6(name):
    report = paper_design(name).constraints()
    assert report.ok, report.summary()


def test_table1_radius_bounds_exclude_table2(paper):
    """Table 1 prints R in [1, 3] m, yet the Table 2 optimum has all radii below 1 m."""
    lo, hi = paper["ga"]["bounds"]["R"]
    report = paper_design("hemisphere").constraints(ConstraintSettings(radius_bounds=(lo, hi)))
    assert report.names == ["GC3a", "GC3b"]


def only(report, prefix):
    assert not report.ok
    assert all(name.startswith(prefix) for name in report.names), report.summary()
    return report


def test_gc1_alone():
    report = only(check_constraints(_modified(_quarter("hemisphere"), theta_x=(0, 0.05))), "GC1")
    assert report.names == ["GC1a"] and "theta_x1 = 0.05" in report.summary()
    assert report.total_amount == pytest.approx(0.05)
    report = only(check_constraints(_modified(_quarter("hemisphere"), theta_Fy=(0, 1.5))), "GC1")
    assert report.names == ["GC1b"] and "theta_Fy1" in report.summary()


def test_gc2_alone():
    q = _quarter("hemisphere")
    report = only(check_constraints(_modified(q, R_x=(2, q.R_x[2] * 1.05))), "GC2")
    assert report.names == ["GC2a"] and "rod x3" in report.summary()


def test_gc3_alone():
    genes = np.array(paper_design("semi-ellipsoid").genes)
    genes[0] = 3.5  # R_x1 above the default 3 m bound
    report = only(Design(paper_target("semi-ellipsoid"), 5, genes).constraints(), "GC3")
    assert report.names == ["GC3a"] and "R_x1 = 3.5" in report.summary()
    assert report.total_amount == pytest.approx(0.5)
    design = paper_design("semi-ellipsoid")
    report = only(design.constraints(ConstraintSettings(angle_bounds=(0.11, np.pi / 2))), "GC3")
    assert report.names == ["GC3c"] and "theta_Fx2" in report.summary()
    report = only(design.constraints(ConstraintSettings(angle_bounds=(0.0, 1.05))), "GC3")
    assert report.names == ["GC3d"] and "theta_Fy2" in report.summary()


def test_gc4_alone():
    genes = np.array(paper_design("semi-ellipsoid").genes)
    genes[2] = 0.25  # R_y1 shorter than rod x3's offset 0.29 m
    report = only(Design(paper_target("semi-ellipsoid"), 5, genes).constraints(), "GC4")
    assert report.names == ["GC4a"] and "rod x3" in report.summary()


def test_gc5_alone():
    genes = np.array(paper_design("hemisphere").genes)
    genes[5] = genes[4] + 0.01  # theta_Fx3 crowds theta_Fx2
    report = only(Design(paper_target("hemisphere"), 5, genes).constraints(), "GC5")
    assert report.names == ["GC5b"]
    assert report.total_amount == pytest.approx(2 * 0.01)  # x family and its y mirror
    disabled = ConstraintSettings(min_angle_gap=0.0, min_final_angle_gap=0.0)
    assert Design(paper_target("hemisphere"), 5, genes).constraints(disabled).ok


def test_gc6_alone():
    genes = np.array(paper_design("hemisphere").genes)
    genes[4], genes[5] = genes[5], genes[4]  # final order of x2 and x3 swapped
    report = only(Design(paper_target("hemisphere"), 5, genes).constraints(), "GC6")
    assert "x2" in report.summary() and "x3" in report.summary()
    assert report.violations[0].amount == pytest.approx(abs(genes[5] - genes[4]))
    assert all(v.amount > 0 for v in report.violations)


def test_violation_amounts_grow_with_the_violation():
    """Graded penalties rank infeasible designs by these amounts, so they must be smooth."""
    genes = np.array(paper_design("semi-ellipsoid").genes)
    amounts = []
    for r_y1 in (0.28, 0.25, 0.2):  # ever shorter than rod x3's offset
        genes[2] = r_y1
        amounts.append(Design(paper_target("semi-ellipsoid"), 5, genes).constraints().total_amount)
    assert 0 < amounts[0] < amounts[1] < amounts[2]
    assert paper_design("semi-ellipsoid").constraints().total_amount == 0.0


def test_gc7_on_node_positions():
    p = np.zeros((4, 3))
    p[:, 2] = [0.0, 0.1, 0.2, 0.3]
    assert check_gc7(p) == (True, 0.0)
    p[2, 2] = -1e-3
    ok, z_min = check_gc7(p)
    assert not ok and z_min == -1e-3


def test_bad_constraint_settings_are_named():
    with pytest.raises(ValueError, match="radius_bounds"):
        ConstraintSettings(radius_bounds=(2.0, 1.0))
    with pytest.raises(ValueError, match="min_angle_gap"):
        ConstraintSettings(min_angle_gap=-1.0)


@pytest.mark.parametrize("name", ["hemisphere", "gaussian"])
def test_table2_reachable(name):
    report = paper_design(name).reachability()
    assert report.ok, report.summary()


def test_table2_paraboloid_not_reachable_at_corner():
    report = paper_design("paraboloid").reachability()
    assert not report.ok
    assert report.worst_ratio == pytest.approx(1.37, abs=0.01)
    assert "x3" in report.where and "y3" in report.where


def test_table2_semi_ellipsoid_worse_than_paraboloid():
    worst = paper_design("semi-ellipsoid").reachability().worst_ratio
    assert worst > paper_design("paraboloid").reachability().worst_ratio


def test_reachability_flags_rod_shorter_than_its_end_distance():
    target = paper_target("hemisphere")
    genes = initial_genes(target, 5)
    genes[0] = 0.45  # rod x1 of length 0.9 m must span 1.0 m
    report = Design(target, 5, genes).reachability()
    assert not report.ok and report.where.startswith("rod x1")


@pytest.mark.parametrize("name", ["hemisphere", "paraboloid", "gaussian", "semi-ellipsoid"])
@pytest.mark.parametrize("n", [5, 7, 9, 11, 13])
def test_initial_guess_is_feasible(name, n):
    target = paper_target(name)
    design = Design(target, n, initial_genes(target, n))
    assert design.constraints().ok, design.constraints().summary()
    Ra, Rb = target.initial_footprint_semi_axes()
    q = design.quarter
    assert q.R_x[0] == pytest.approx(Ra) and q.R_y[0] == pytest.approx(Rb)
    assert q.spacing_x == pytest.approx(2 * Rb / (n + 1))
    assert q.spacing_y == pytest.approx(2 * Ra / (n + 1))
    # every footprint end lies on the guessed outline
    for rod in design.layout.rods:
        e = rod.footprint_ends
        assert np.allclose((e[:, 0] / Ra) ** 2 + (e[:, 1] / Rb) ** 2, 1.0)


def test_initial_guess_hemisphere_radius():
    """Eq. (19): the flat disc with the hemisphere's area 2 pi r² has radius r sqrt(2)."""
    target = paper_target("hemisphere")
    assert initial_genes(target, 5)[0] == pytest.approx(0.5 * np.sqrt(2), rel=1e-9)


def test_initial_guess_parametric_reading_projects_radially():
    target = paper_target("semi-ellipsoid")
    polar = Design(target, 5, initial_genes(target, 5, "polar"), "polar").layout
    param = Design(target, 5, initial_genes(target, 5, "parametric"), "parametric").layout
    for p, q in zip(polar.rods, param.rods, strict=True):
        assert np.allclose(p.final_ends, q.final_ends)
        # radial projection: the final end lies on the ray through the footprint end
        for e, f in zip(p.footprint_ends, p.final_ends, strict=True):
            assert abs(e[0] * f[1] - e[1] * f[0]) < 1e-12

"""Stability suite: hard designs through every solver / joint / model combination that claims to
handle them, and the multistability search.

Every run must end cleanly: a bool ``converged``, a reason, no NaN/inf in positions, strains
or energies, GC7 consistent with z_min. Where we claim convergence (shared node and implicit
springs, static and dynamic) the run must converge. We claim nothing for the explicit spring:
with lagged spring forces it is stable only for springs softer than the rods and accurate only
for stiff ones (README, joint-method study); at k_s = 10 and 100 EI it blows up in the first
steps, and the suite checks only that it says so cleanly. Measured non-convergence of a claimed
combination is listed in ``Case.known_failures`` with its reason.

Quick part: ``pytest tests/validation/test_stability_suite.py``; everything:
``pytest -m slow tests/validation/test_stability_suite.py`` (dynamic runs, 26 rods on the slower
paths).
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pytest

from gridshell.design.constraints import ConstraintSettings
from gridshell.design.design import Design, paper_design
from gridshell.design.initial_guess import initial_genes
from gridshell.mechanics.network import gridshell_network
from gridshell.mechanics.section import Section
from gridshell.simulation import (
    Imperfection,
    SimulationSettings,
    simulate,
    simulate_network,
)
from gridshell.simulation.equilibria import (
    find_equilibria,
    find_equilibria_network,
    imperfection_trials,
    total_energy,
)
from gridshell.solvers.dynamic import DynamicSettings
from gridshell.surfaces import paper_target, target_from_config

COMBOS = {
    "static-shared": {"solver": "static"},
    "static-shared-full": {"solver": "static", "model": "full"},
    "static-spring-implicit": {"solver": "static", "joint": "spring-implicit"},
    "dynamic-shared": {"solver": "dynamic"},
    "dynamic-shared-full": {"solver": "dynamic", "model": "full"},
    "dynamic-spring-implicit": {"solver": "dynamic", "joint": "spring-implicit"},
    "dynamic-spring-explicit": {"solver": "dynamic", "joint": "spring-explicit"},
}
NO_CLAIM = {"dynamic-spring-explicit"}  # lagged springs: clean status only (see docstring)
SLOW = {"dynamic-shared", "dynamic-shared-full", "dynamic-spring-implicit"}
CENTRELINE = tuple(c for c in COMBOS if "full" not in c)
FAILURE = re.compile(
    r"blow-up|stalled|gave up|not converged|not at rest|time step failed|"
    r"buckled through|line search|descent|non-finite"
)


@dataclass(frozen=True)
class Case:
    """A hard design, the settings that make it hard, the combinations run on it (extra slow
    ones in ``slow``), measured failures of claimed combinations (combination -> reason
    pattern) and an extra check(result, design, settings, combo) of converged results."""

    build: Callable[[], Design]
    settings: dict = field(default_factory=dict)
    combos: tuple[str, ...] = CENTRELINE
    slow: frozenset = frozenset()
    known_failures: dict = field(default_factory=dict)
    check: Callable | None = None


def _hemisphere_with(index: int, value: float) -> Design:
    genes = np.array(paper_design("hemisphere").genes)
    genes[index] = value
    return Design(paper_target("hemisphere"), 5, genes)


def _guess(target: str, n: int) -> Design:
    return Design(paper_target(target), n, initial_genes(paper_target(target), n))


def tiny_end_design() -> Design:
    """Rods x3/y3 end 0.5 % of a cell beyond their last crossing (see test_simulate)."""
    return _hemisphere_with(3, np.arctan(1.0 / (1.0 + 0.005 / 2.0)))


def gc5_bound_design() -> Design:
    """theta_x3 - theta_x2 exactly the GC5a gap L_theta = 0.02 rad: valid, at the bound."""
    genes = paper_design("hemisphere").genes
    return _hemisphere_with(3, genes[2] + ConstraintSettings().min_angle_gap)


def near_coincident_design() -> Design:
    """theta_x3 only 1e-3 rad above theta_x2 (GC5a off): rods x2 and x3 end on almost the same
    ray from the centre, x3 twice as long as x2 with 0.95 m free end stubs."""
    return _hemisphere_with(3, paper_design("hemisphere").genes[2] + 1e-3)


def _check_unbuildable(result, design, settings, combo):
    """The Table 2 semi-ellipsoid stretches its rods ~200 %: reported, not a failure."""
    assert result.max_strain > 0.5


def _check_not_merged(result, design, settings, combo):
    assert not result.network.merged_ends


def _check_stiff_springs(result, design, settings, combo):
    if combo.endswith("implicit"):
        assert 0 < result.joint_gap < 1e-5  # 100 EI springs hold the joints shut


def _check_valid_at_bound(result, design, settings, combo):
    genes = design.genes
    assert genes[3] - genes[2] == pytest.approx(ConstraintSettings().min_angle_gap, abs=1e-15)
    assert design.constraints().ok and design.reachability().ok


def _check_degenerate(result, design, settings, combo):
    assert not design.constraints().ok
    assert design.constraints(ConstraintSettings(min_angle_gap=0.0)).ok


def _check_multistable(result, design, settings, combo):
    """Static: the biased run ends on the upper of >= 2 stable equilibria of clearly different
    energy (289.8 J; 273.9 J exists). Dynamic: the paper's protocol reaches the lower one."""
    if combo == "static-shared":
        search = find_equilibria(design, settings, imperfections=2, seed=0)
        energies = [eq.energy for eq in search.equilibria]
        assert max(energies) - min(energies) > 0.01 * max(energies), search.summary()
        default = search.equilibria[search.default_index]
        assert default.distance == 0.0 and default.energy > 1.01 * min(energies)
    elif combo == "dynamic-shared":
        static = simulate(design, dataclasses.replace(settings, solver="static"))
        assert static.stability.stable and result.stability.stable
        assert total_energy(result) < 0.99 * total_energy(static)


#: bias_gravity = 0 on the Table 2 hemisphere, measured: only the static shared-node solver
#: leaves the flat compressed saddle (along negative curvature, downward: the mirror image of
#: the upward shell); every other path converges to the flat state (z = 0, 37 % compression),
#: reported unstable. Nothing ends upward without the bias.
def _check_no_bias(result, design, settings, combo):
    """Without the bias nothing selects a branch: the flat compressed state is a symmetric
    saddle, and whether (and which way) a run leaves it is decided by round-off. Either the run
    stays exactly flat and says it ended unstable, or it left the saddle for a stable dome (up
    or down) and says so."""
    assert "no bias" in result.selection
    z = result.positions[:, 2]
    if np.abs(z).max() < 1e-9:
        assert result.gc7_ok and not result.stability.stable
        assert "unstable" in result.selection
    else:
        assert result.stability.stable and np.abs(z).max() > 0.4
        assert "left an unstable equilibrium" in result.selection
        assert result.gc7_ok == (result.z_min >= 0.0)


CASES = {
    "26 rods": Case(
        lambda: _guess("gaussian", 13),
        slow=frozenset({"static-spring-implicit", "static-shared-full"}),
        combos=(*CENTRELINE, "static-shared-full"),
    ),
    "semi-ellipsoid Table 2": Case(
        lambda: paper_design("semi-ellipsoid"), combos=tuple(COMBOS), check=_check_unbuildable
    ),
    "semi-ellipsoid guess": Case(
        lambda: _guess("semi-ellipsoid", 5),
        combos=tuple(COMBOS),
        known_failures={"static-shared-full": "buckled through"},
    ),
    "tiny end stub": Case(
        tiny_end_design, {"min_end_fraction": 0.0}, combos=tuple(COMBOS), check=_check_not_merged
    ),
    "extreme shrink": Case(
        lambda: Design(
            target_from_config("small", {"kind": "hemisphere", "r_F": 0.15}),
            5,
            initial_genes(paper_target("hemisphere"), 5),
        ),
        combos=tuple(COMBOS),
    ),
    "stiff springs, dt 1e-2": Case(
        lambda: paper_design("hemisphere"),
        {"spring_stiffness": 100.0, "dynamic": DynamicSettings(dt=1e-2, max_dt_cuts=0)},
        combos=(
            "static-spring-implicit",
            "dynamic-shared",
            "dynamic-spring-implicit",
            "dynamic-spring-explicit",
        ),
        check=_check_stiff_springs,
    ),
    "slender r 1 mm": Case(
        lambda: paper_design("hemisphere"), {"section": Section(radius=1e-3)}, combos=tuple(COMBOS)
    ),
    "thick r 5 cm": Case(
        lambda: paper_design("hemisphere"), {"section": Section(radius=0.05)}, combos=tuple(COMBOS)
    ),
    "at the GC5a bound": Case(gc5_bound_design, check=_check_valid_at_bound),
    "near-coincident rods": Case(near_coincident_design, check=_check_degenerate),
    "multistable": Case(lambda: _guess("gaussian", 5), check=_check_multistable),
    "no upward bias": Case(
        lambda: paper_design("hemisphere"),
        {"bias_gravity": 0.0},
        combos=tuple(COMBOS),
        check=_check_no_bias,
    ),
}


def _params():
    for name, case in CASES.items():
        for combo in case.combos:
            slow = combo in SLOW or combo in case.slow
            yield pytest.param(
                name, combo, id=f"{name} | {combo}", marks=[pytest.mark.slow] if slow else []
            )


def settings_for(case: Case, combo: str) -> SimulationSettings:
    return SimulationSettings(**{**COMBOS[combo], **case.settings})


def assert_clean(result):
    """A status and a reason, nothing non-finite, GC7 consistent with the positions."""
    assert isinstance(result.converged, bool) and isinstance(result.reason, str) and result.reason
    assert result.converged or FAILURE.search(result.reason), result.reason
    for name in ("positions", "strain"):
        assert np.all(np.isfinite(getattr(result, name))), name
    assert np.isfinite(result.residual) and np.isfinite(result.z_min)
    assert all(np.isfinite(v) for v in result.energies.values()), result.energies
    assert result.z_min == result.positions[:, 2].min()
    assert result.gc7_ok == (result.z_min >= -1e-9)
    assert result.selection


@pytest.mark.parametrize("case, combo", list(_params()))
def test_hard_case(case, combo):
    spec = CASES[case]
    design, settings = spec.build(), settings_for(spec, combo)
    result = simulate(design, settings)
    assert_clean(result)
    if combo in spec.known_failures:  # round-off decides: converged on some machines
        assert result.converged or re.search(spec.known_failures[combo], result.reason)
    elif combo not in NO_CLAIM:
        assert result.converged, result.reason
    if spec.check is not None and result.converged:
        spec.check(result, design, settings, combo)


def test_explicit_springs_blow_up_cleanly_at_stiff_k():
    """What the table's explicit runs show, pinned: a blow-up, reported, at the last good state."""
    result = simulate(
        paper_design("hemisphere"),
        SimulationSettings(solver="dynamic", joint="spring-explicit", spring_stiffness=100.0),
    )
    assert not result.converged and "blow-up" in result.reason
    assert not result.stability.stable and "did not converge" in result.stability.method
    assert np.abs(result.positions).max() < 10.0 * np.abs(result.network.rest_positions).max()


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"solver": "static", "joint": "spring-explicit"}, "needs solver='dynamic'"),
        ({"solver": "implicit"}, "unknown solver"),
        ({"joint": "glue"}, "unknown joint"),
        ({"model": "beam"}, "unknown model"),
        ({"joint": "spring-implicit", "spring_stiffness": -1.0}, "spring_stiffness"),
    ],
    ids=[
        "explicit spring with the static solver",
        "unknown solver",
        "unknown joint",
        "unknown model",
        "negative k_s",
    ],
)
def test_unsupported_combination_raises(kwargs, message):
    with pytest.raises(ValueError, match=message):
        SimulationSettings(**kwargs)


def test_centreline_model_with_an_elliptic_section_raises():
    settings = SimulationSettings(model="centreline", section=Section(radius_2=0.005))
    with pytest.raises(ValueError, match="isotropic"):
        simulate(paper_design("hemisphere"), settings)


def test_network_joint_mismatch_raises():
    layout = paper_design("hemisphere").layout
    with pytest.raises(ValueError, match="joint='spring'"):
        simulate_network(
            gridshell_network(layout, 2),
            SimulationSettings(joint="spring-implicit", nodes_per_cell=2),
        )


# --- multistability --------------------------------------------------------------------------


@pytest.fixture(scope="module")
def hemisphere_search():
    return find_equilibria(
        paper_design("hemisphere"), SimulationSettings(nodes_per_cell=2), imperfections=2, seed=0
    )


def test_hemisphere_has_only_the_upward_shell_and_its_mirror(hemisphere_search):
    s = hemisphere_search
    assert len(s.equilibria) == 2 and s.default_index == 0
    up, down = s.equilibria
    assert up.distance == 0.0 and up.z_min >= 0.0 and "default" in up.trials
    assert down.z_min < -0.4 and down.mirror_of == 0 and down.mirror == "(x, y, z) -> (x, y, -z)"
    assert down.energy == pytest.approx(up.energy, rel=1e-9)
    assert "bias -9.81" in down.trials
    assert sum(eq.count for eq in s.equilibria) + len(s.rejected) == 5
    assert "upward bias gravity 9.81" in s.default.selection
    text = s.summary()
    assert "default result: equilibrium #1 of 2" in text and "mirror" in text


def test_search_is_reproducible(hemisphere_search):
    again = find_equilibria(
        paper_design("hemisphere"), SimulationSettings(nodes_per_cell=2), imperfections=2, seed=0
    )
    assert (
        again.table()
        .drop(columns="energy [J]")
        .equals(hemisphere_search.table().drop(columns="energy [J]"))
    )
    for a, b in zip(again.equilibria, hemisphere_search.equilibria, strict=True):
        assert a.energy == pytest.approx(b.energy, rel=1e-12)
        np.testing.assert_allclose(a.positions, b.positions, atol=1e-12)


def test_trials_are_seeded_and_extend():
    short, long = imperfection_trials(2, seed=3), imperfection_trials(5, seed=3)
    assert long[: len(short)] == short
    assert [t.label for t in long] == [
        "bias +9.81",
        "bias -9.81",
        "no bias",
        "load#1",
        "shape#2",
        "load#3",
        "shape#4",
        "load#5",
    ]
    assert imperfection_trials(2, seed=4)[3] != short[3]
    assert all(t.bias_gravity == 0.0 for t in long[2:])
    with pytest.raises(ValueError, match=">= 0"):
        imperfection_trials(-1)


def test_same_equilibrium_needs_both_energy_and_shape_within_tolerance(hemisphere_search):
    """Equal energies are not enough: the mirror image (1 m away) is a separate equilibrium
    until the shape tolerance exceeds that distance."""
    loose = find_equilibria(
        paper_design("hemisphere"),
        SimulationSettings(nodes_per_cell=2),
        imperfections=0,
        distance_tol=2.0,
    )
    assert len(loose.equilibria) == 1 and loose.equilibria[0].count == 3


def test_fig9_scene_is_multistable_with_the_static_solver():
    """Fig. 9 scene (4 edges per cell): the upward bias selects the symmetric dome (523.7 J),
    and the trials find another stable state: its mirror image below the ground, and on some
    machines a lower, asymmetric state above it (503.9 J). Which states the unbiased run and the
    seeded random loads reach is decided by round-off, so the test names no trial's outcome."""
    from gridshell.studies.joint_methods import scene_network

    search = find_equilibria_network(
        scene_network(4, "shared"), SimulationSettings(), imperfections=4
    )
    energies = [round(eq.energy, 1) for eq in search.equilibria]
    assert len(search.equilibria) >= 2 and 523.7 in energies
    assert set(energies) <= {503.9, 523.7}, energies
    default = search.equilibria[search.default_index]
    assert default.energy == pytest.approx(523.66, abs=0.01) and default.z_min >= 0.0
    assert all(eq.distance > 0.1 for eq in search.equilibria if eq is not default)
    low = search.equilibria[0]
    assert low.energy < default.energy - 1.0 or low is default
    if low is not default:
        assert low.z_min >= 0.0, low


def test_imperfect_runs_break_the_symmetry_and_record_it():
    design = paper_design("hemisphere")
    settings = SimulationSettings(bias_gravity=0.0, nodes_per_cell=2)
    result = simulate(design, settings, imperfection=Imperfection(load=9.81, seed=1))
    assert_clean(result)
    assert result.symmetry.startswith("none (an imperfection")
    assert "random out-of-plane load up to 9.81 m/s^2 (seed 1)" in result.selection
    assert total_energy(result) == pytest.approx(sum(result.energies.values()))
    flipped = simulate(design, settings, imperfection=Imperfection(load=-9.81, seed=1))
    assert result.z_min >= 0.0 > flipped.z_min  # the load's sign picks up or down
    np.testing.assert_allclose(flipped.positions * [1, 1, -1], result.positions, atol=1e-9)
    with pytest.raises(ValueError, match="bias_gravity = 0"):
        simulate(
            design,
            dataclasses.replace(settings, bias_gravity=9.81),
            imperfection=Imperfection(shape=1e-3),
        )

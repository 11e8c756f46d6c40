"""Forward simulator: solvers agree, symmetric designs give symmetric shells, hard cases stay
clean (a status, never NaN)."""

import dataclasses

import numpy as np
import pytest
from scipy.spatial import cKDTree

from gridshell.design.design import Design, paper_design
from gridshell.design.initial_guess import initial_genes
from gridshell.mechanics.section import Section
from gridshell.simulation import Imperfection, SimulationSettings, simulate
from gridshell.solvers.dynamic import DynamicSettings
from gridshell.surfaces import paper_target, target_from_config


def assert_clean(result):
    assert np.all(np.isfinite(result.positions))
    assert np.all(np.isfinite(result.strain))
    assert np.isfinite(result.residual) and isinstance(result.reason, str) and result.reason
    assert all(np.isfinite(v) for v in result.energies.values())


@pytest.fixture(scope="module")
def hemisphere_static():
    return simulate(paper_design("hemisphere"))


def test_static_and_dynamic_reach_the_same_hemisphere(hemisphere_static):
    dynamic = simulate(paper_design("hemisphere"), SimulationSettings(solver="dynamic"))
    assert hemisphere_static.converged and dynamic.converged, dynamic.reason
    gap = np.linalg.norm(hemisphere_static.positions - dynamic.positions, axis=1).max()
    assert gap <= 1e-3
    assert dynamic.stability.stable and hemisphere_static.stability.stable


def _mirror_map(rest, transform):
    """Index of the node whose rest position is transform(rest) for every node."""
    dist, index = cKDTree(rest).query(transform(rest))
    assert dist.max() < 1e-9
    return index


@pytest.mark.parametrize("name", ["x -> -x", "y -> -y", "x <-> y"])
def test_symmetric_design_gives_symmetric_shape(hemisphere_static, name):
    flips = {
        "x -> -x": lambda p: p * [-1, 1, 1],
        "y -> -y": lambda p: p * [1, -1, 1],
        "x <-> y": lambda p: p[:, [1, 0, 2]],
    }
    mirror = flips[name]
    r = hemisphere_static
    index = _mirror_map(r.network.rest_positions, mirror)
    assert np.abs(mirror(r.positions) - r.positions[index]).max() <= 1e-6


def test_upward_shell_with_small_strain(hemisphere_static):
    r = hemisphere_static
    assert r.converged and r.stability.stable and r.gc7_ok
    assert r.positions[:, 2].max() > 0.3
    assert r.max_strain < 0.01
    assert r.model == "centreline" and "isotropic" in r.model_reason


def test_failed_solve_is_a_clean_result():
    result = simulate(paper_design("hemisphere"), SimulationSettings(max_iterations=1))
    assert not result.converged
    assert "lambda" in result.reason or "iterations" in result.reason
    assert_clean(result)


def test_bad_settings_are_named():
    with pytest.raises(ValueError, match="'implicit'"):
        SimulationSettings(solver="implicit")
    with pytest.raises(ValueError, match="'beam'"):
        SimulationSettings(model="beam")
    with pytest.raises(ValueError, match="nodes_per_cell"):
        simulate(paper_design("hemisphere"), SimulationSettings(nodes_per_cell=0))
    with pytest.raises(ValueError, match="radius"):
        Section(radius=-1.0)


def _tiny_end_design(fraction_of_cell: float) -> Design:
    """Hemisphere design whose rods x3/y3 end ``fraction_of_cell`` of a cell beyond their
    last crossing (half length 2 d (1 + f / 2) = 2 d cot(theta_x3))."""
    genes = np.array(paper_design("hemisphere").genes)
    genes[3] = np.arctan(1.0 / (1.0 + fraction_of_cell / 2.0))
    return Design(paper_target("hemisphere"), 5, genes)


@pytest.mark.parametrize("min_end_fraction", [0.0, 0.05])
def test_tiny_end_segment(min_end_fraction):
    design = _tiny_end_design(0.005)
    result = simulate(design, SimulationSettings(min_end_fraction=min_end_fraction))
    assert_clean(result)
    assert result.converged, result.reason
    assert bool(result.network.merged_ends) == (min_end_fraction > 0)


HARD_CASES = {
    "26 rods": lambda: (
        Design(paper_target("gaussian"), 13, initial_genes(paper_target("gaussian"), 13)),
        {},
    ),
    "12-gene semi-ellipsoid": lambda: (paper_design("semi-ellipsoid"), {}),
    "extreme shrink": lambda: (
        Design(
            target_from_config("small", {"kind": "hemisphere", "r_F": 0.15}),
            5,
            initial_genes(paper_target("hemisphere"), 5),
        ),
        {},
    ),
    "slender rod r = 1 mm": lambda: (paper_design("hemisphere"), {"section": Section(radius=1e-3)}),
    "thick rod r = 5 cm": lambda: (paper_design("hemisphere"), {"section": Section(radius=0.05)}),
}


@pytest.mark.parametrize("case", list(HARD_CASES))
def test_hard_cases_finish_cleanly(case):
    design, overrides = HARD_CASES[case]()
    result = simulate(design, dataclasses.replace(SimulationSettings(), **overrides))
    assert_clean(result)
    if case != "extreme shrink":
        assert result.converged, result.reason


def test_warm_start_reaches_the_same_equilibrium_faster(hemisphere_static):
    design = paper_design("hemisphere")
    genes = np.array(design.genes)
    genes[4] += 1e-3
    nearby = Design(design.target, 5, genes)
    warm = simulate(nearby, warm_start=hemisphere_static)
    cold = simulate(nearby)
    assert warm.converged and cold.converged
    assert warm.iterations < cold.iterations / 3
    assert np.abs(warm.positions - cold.positions).max() <= 1e-6


def test_warm_start_from_an_asymmetric_equilibrium_keeps_it():
    """The 18-rod initial Gaussian design leaves a symmetric saddle. A warm start from that
    state works on the unknowns of the mirrors it keeps (the full reduction would project it
    back onto the saddle) and stays on its stable branch."""
    target = paper_target("gaussian")
    genes = np.array(initial_genes(target, 9))
    settings = SimulationSettings(nodes_per_cell=2)
    base = simulate(Design(target, 9, genes), settings)
    assert base.stability.stable and "left it" in base.symmetry
    genes[4] += 1e-3
    warm = simulate(Design(target, 9, genes), settings, warm_start=base)
    assert warm.converged and warm.stability.stable
    assert warm.selection == "warm start from a nearby design's equilibrium (keeps its branch)"
    assert warm.symmetry == (
        "4-fold mirror symmetry: 675 free DOFs -> 172 unknowns (warm start keeps 4 of 8 mirrors)"
    )
    assert np.linalg.norm(warm.positions - base.positions, axis=1).max() < 0.01


def test_result_says_what_selected_the_branch(hemisphere_static):
    assert hemisphere_static.selection == (
        "upward bias gravity 9.81 m/s^2 (static pre-load and lambda <= 0.3)"
    )
    genes = np.array(paper_design("hemisphere").genes)
    genes[4] += 1e-3
    warm = simulate(Design(paper_target("hemisphere"), 5, genes), warm_start=hemisphere_static)
    assert warm.selection.startswith("warm start")
    down = simulate(
        paper_design("hemisphere"), SimulationSettings(bias_gravity=-2.0, nodes_per_cell=1)
    )
    assert down.selection.startswith("downward bias gravity 2 m/s^2") and down.z_min < 0
    quick = DynamicSettings(total_time=0.02, actuation_time=0.02, relax_steps=1)
    dynamic = simulate(
        paper_design("hemisphere"),
        SimulationSettings(solver="dynamic", nodes_per_cell=1, dynamic=quick),
    )
    assert dynamic.selection == "upward bias gravity 9.81 m/s^2 (t <= 3 s)"


def test_imperfection_is_seeded_smooth_and_validated():
    rest = simulate(
        paper_design("hemisphere"), SimulationSettings(nodes_per_cell=1)
    ).network.rest_positions
    a, b = Imperfection(load=1.0, seed=5).field(rest), Imperfection(load=1.0, seed=5).field(rest)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a).max() == pytest.approx(1.0)
    assert not np.allclose(a, Imperfection(load=1.0, seed=6).field(rest))
    assert Imperfection().describe() == "no imperfection"
    with pytest.raises(ValueError, match="finite"):
        Imperfection(load=float("inf"))
    settings = SimulationSettings(bias_gravity=0.0, nodes_per_cell=1)
    runs = [
        simulate(
            paper_design("hemisphere"), settings, imperfection=Imperfection(shape=5e-3, seed=2)
        )
        for _ in range(2)
    ]
    np.testing.assert_array_equal(runs[0].positions, runs[1].positions)
    assert (
        "initial out-of-plane offset up to 5 mm (seed 2) (static: no pre-load, no bias)"
        in runs[0].selection
    )


def test_leaving_a_saddle_keeps_the_buckling_sequence():
    """The 18-rod initial Gaussian design leaves its symmetric saddle: the snapshots before full
    actuation are those of the path, the one at lambda = 1 is the stable state reached."""
    target = paper_target("gaussian")
    design = Design(target, 9, initial_genes(target, 9))
    wanted = (0.0, 0.1, 0.2, 1.0)
    result = simulate(design, SimulationSettings(nodes_per_cell=2, snapshots=wanted))
    assert "left it" in result.symmetry
    assert [s for s, _ in result.snapshots] == list(wanted)
    np.testing.assert_array_equal(result.snapshots[-1][1], result.positions)

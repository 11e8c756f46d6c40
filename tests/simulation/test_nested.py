"""Nested solves (continuation at a coarse resolution, Newton finish at the fine one) land on the
equilibrium of the plain fine continuation, say which branch they took, reuse a coarse result a
caller has, and fall back to the plain continuation when the finish fails."""

import dataclasses

import numpy as np
import pytest

from gridshell.design.design import Design, paper_design
from gridshell.design.initial_guess import initial_genes
from gridshell.mechanics.base import NetworkModel
from gridshell.mechanics.network import gridshell_network
from gridshell.mechanics.prolongation import edges_per_cell, prolongate
from gridshell.mechanics.section import Section
from gridshell.simulation import SimulationSettings, simulate, simulate_network
from gridshell.surfaces import paper_target

SAME = 1e-5  # m: "the same equilibrium" (0.01 mm)


def gap(a, b) -> float:
    """Largest node distance between two results on one network (m)."""
    return float(np.linalg.norm(a.positions - b.positions, axis=1).max())


def gaussian_initial(n: int) -> Design:
    target = paper_target("gaussian")
    return Design(target, n, initial_genes(target, n))


def assert_same_equilibrium(nested, plain):
    assert plain.converged and nested.converged, (plain.reason, nested.reason)
    assert gap(nested, plain) <= SAME
    assert nested.stability.stable == plain.stability.stable
    assert nested.n_free == plain.n_free


@pytest.fixture(scope="module")
def hemisphere_plain():
    return simulate(paper_design("hemisphere"), SimulationSettings(nodes_per_cell=16))


@pytest.fixture(scope="module")
def hemisphere_coarse():
    return simulate(paper_design("hemisphere"), SimulationSettings(nodes_per_cell=4))


@pytest.fixture(scope="module")
def hemisphere_nested():
    settings = SimulationSettings(nodes_per_cell=16, coarse_nodes_per_cell=4)
    return simulate(paper_design("hemisphere"), settings)


def test_nested_hemisphere_matches_the_plain_fine_solve(hemisphere_nested, hemisphere_plain):
    assert_same_equilibrium(hemisphere_nested, hemisphere_plain)
    assert hemisphere_nested.stability.stable
    assert hemisphere_nested.iterations < hemisphere_plain.iterations / 3
    assert hemisphere_nested.symmetry == hemisphere_plain.symmetry  # the finish is reduced too
    assert hemisphere_nested.steps == 1


def test_nested_result_records_what_was_done(hemisphere_nested):
    result = hemisphere_nested
    assert result.selection.startswith(
        "branch of the coarse solve at 4 edges per cell (upward bias gravity 9.81 m/s^2"
    )
    assert "interpolated to 16 edges per cell and finished by Newton at lambda = 1" in (
        result.selection
    )
    assert result.coarse is not None and result.coarse.converged
    assert result.coarse.network.n_nodes < result.network.n_nodes
    assert result.wall_time > result.coarse.wall_time
    settings = SimulationSettings(nodes_per_cell=16, coarse_nodes_per_cell=4)
    assert settings.as_dict()["coarse_nodes_per_cell"] == 4
    assert SimulationSettings().as_dict()["coarse_nodes_per_cell"] is None


def test_nested_snapshots_are_the_coarse_ones_interpolated_and_the_fine_end():
    design = paper_design("hemisphere")
    wanted = (0.0, 0.2, 1.0)
    coarse = simulate(design, SimulationSettings(nodes_per_cell=2, snapshots=wanted))
    settings = SimulationSettings(nodes_per_cell=8, coarse_nodes_per_cell=2, snapshots=wanted)
    nested = simulate(design, settings, coarse=coarse)
    assert [s for s, _ in nested.snapshots] == list(wanted)
    for (_, fine), (_, rough) in zip(nested.snapshots[:-1], coarse.snapshots, strict=False):
        np.testing.assert_allclose(
            fine, prolongate(coarse.network, rough, nested.network), atol=1e-12
        )
    np.testing.assert_array_equal(nested.snapshots[-1][1], nested.positions)


def test_a_coarse_result_the_caller_has_is_reused(hemisphere_coarse, hemisphere_nested):
    settings = SimulationSettings(nodes_per_cell=16, coarse_nodes_per_cell=4)
    reused = simulate(paper_design("hemisphere"), settings, coarse=hemisphere_coarse)
    assert reused.coarse is hemisphere_coarse
    np.testing.assert_array_equal(reused.positions, hemisphere_nested.positions)


def test_the_own_coarse_solve_is_not_scored(hemisphere_coarse, hemisphere_nested):
    """The coarse solve a nested setting runs only selects the branch: no fit to the target
    (a caller's coarse result, with its fit, gives the same fine result, as above)."""
    assert hemisphere_nested.coarse.fit is None and hemisphere_nested.fit is not None
    assert hemisphere_coarse.fit is not None
    np.testing.assert_array_equal(hemisphere_nested.coarse.positions, hemisphere_coarse.positions)
    assert hemisphere_nested.coarse.stability == hemisphere_coarse.stability


def test_mismatched_coarse_results_are_rejected(hemisphere_coarse):
    design = paper_design("hemisphere")
    with pytest.raises(ValueError, match="4 edges per cell but the settings say"):
        simulate(
            design,
            SimulationSettings(nodes_per_cell=8, coarse_nodes_per_cell=2),
            coarse=hemisphere_coarse,
        )
    with pytest.raises(ValueError, match="coarse_nodes_per_cell=None"):
        simulate(design, SimulationSettings(nodes_per_cell=8), coarse=hemisphere_coarse)
    network = gridshell_network(design.layout, 8)
    with pytest.raises(ValueError, match="needs the coarse solve"):
        simulate_network(network, SimulationSettings(nodes_per_cell=8, coarse_nodes_per_cell=4))
    other = simulate(paper_design("gaussian"), SimulationSettings(nodes_per_cell=1))
    with pytest.raises(ValueError, match="not two resolutions of one layout"):
        simulate(
            design, SimulationSettings(nodes_per_cell=8, coarse_nodes_per_cell=1), coarse=other
        )


@pytest.mark.parametrize(
    "overrides, match",
    [
        ({"coarse_nodes_per_cell": 0}, "integer >= 1"),
        ({"coarse_nodes_per_cell": 2.5}, "integer >= 1"),
        ({"coarse_nodes_per_cell": True}, "integer >= 1"),
        ({"coarse_nodes_per_cell": 4}, "must be below nodes_per_cell"),
        ({"coarse_nodes_per_cell": 2, "solver": "dynamic"}, "static continuation"),
    ],
)
def test_bad_nested_settings_are_named(overrides, match):
    with pytest.raises(ValueError, match=match):
        SimulationSettings(**{"nodes_per_cell": 4, **overrides})


def test_failed_finish_falls_back_to_the_plain_continuation():
    """A far-off coarse state (heights twentyfold) with a small Newton budget: the finish fails,
    the plain continuation runs and the result says so."""
    design = paper_design("hemisphere")
    coarse = simulate(design, SimulationSettings(nodes_per_cell=2))
    far = dataclasses.replace(coarse, positions=coarse.positions * [1.0, 1.0, 20.0])
    settings = SimulationSettings(nodes_per_cell=4, coarse_nodes_per_cell=2, max_iterations=8)
    nested = simulate(design, settings, coarse=far)
    plain = simulate(design, dataclasses.replace(settings, coarse_nodes_per_cell=None))
    assert "Newton from the coarse equilibrium failed" in nested.selection
    assert nested.selection.endswith("plain continuation")
    assert nested.converged and nested.iterations == plain.iterations
    np.testing.assert_array_equal(nested.positions, plain.positions)


def test_failed_coarse_solve_falls_back_to_the_plain_continuation():
    settings = SimulationSettings(nodes_per_cell=4, coarse_nodes_per_cell=2, max_iterations=1)
    result = simulate(paper_design("hemisphere"), settings)
    assert not result.coarse.converged and not result.converged
    assert "; coarse solve at 2 edges per cell failed (" in result.selection
    assert result.selection.endswith("plain continuation")
    assert np.all(np.isfinite(result.positions))


def test_multistable_gaussian_initial_design_keeps_the_static_branch():
    """The 10-rod initial Gaussian design has several stable states (static and dynamic
    protocols reach different ones); the nested solve reaches the plain static one."""
    design = gaussian_initial(5)
    plain = simulate(design, SimulationSettings(nodes_per_cell=16))
    nested = simulate(design, SimulationSettings(nodes_per_cell=16, coarse_nodes_per_cell=4))
    assert_same_equilibrium(nested, plain)
    assert nested.stability.stable


@pytest.mark.parametrize(
    "overrides",
    [{"joint": "spring-implicit"}, {"model": "full"}],
    ids=["spring joints", "full model"],
)
def test_nested_solve_with_other_joints_and_models(overrides):
    design = paper_design("hemisphere")
    plain = simulate(design, SimulationSettings(nodes_per_cell=4, **overrides))
    nested = simulate(
        design, SimulationSettings(nodes_per_cell=4, coarse_nodes_per_cell=2, **overrides)
    )
    assert_same_equilibrium(nested, plain)


@pytest.mark.slow
def test_nested_anisotropic_section_sets_the_twist():
    """Full model with an elliptic section: twist starts at zero on the fine network and Newton
    finds the same twisted equilibrium as the plain continuation."""
    design = paper_design("hemisphere")
    section = Section(radius_2=0.006)
    plain = simulate(design, SimulationSettings(nodes_per_cell=8, section=section))
    nested = simulate(
        design, SimulationSettings(nodes_per_cell=8, coarse_nodes_per_cell=2, section=section)
    )
    assert plain.model == nested.model == "full"
    assert_same_equilibrium(nested, plain)
    assert nested.energies["twist"] == pytest.approx(plain.energies["twist"], rel=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["hemisphere", "gaussian"])
def test_table2_designs_at_32_edges_per_cell(name):
    design = paper_design(name)
    plain = simulate(design, SimulationSettings(nodes_per_cell=32))
    for coarse in (2, 4, 8):
        nested = simulate(
            design, SimulationSettings(nodes_per_cell=32, coarse_nodes_per_cell=coarse)
        )
        assert_same_equilibrium(nested, plain)
        assert nested.stability.stable


@pytest.mark.slow
def test_multistable_design_follows_the_branch_of_its_coarse_solve():
    """Static and dynamic protocols reach different stable states of the 10-rod initial
    Gaussian design; the nested solve stays on the branch of whichever coarse solve it is
    given, and its selection says which."""
    design = gaussian_initial(5)
    plain = simulate(design, SimulationSettings(nodes_per_cell=32))
    static = simulate(design, SimulationSettings(nodes_per_cell=32, coarse_nodes_per_cell=4))
    assert_same_equilibrium(static, plain)
    dynamic_coarse = simulate(design, SimulationSettings(solver="dynamic", nodes_per_cell=4))
    assert dynamic_coarse.converged and dynamic_coarse.stability.stable
    assert gap(dynamic_coarse, static.coarse) > 0.05  # m: another stable state
    settings = SimulationSettings(nodes_per_cell=32, coarse_nodes_per_cell=4)
    dynamic = simulate(design, settings, coarse=dynamic_coarse)
    assert dynamic.converged and dynamic.stability.stable
    assert gap(dynamic, plain) > 0.05
    assert "(t <= 3 s)" in dynamic.selection and "(t <= 3 s)" not in static.selection


def test_the_finish_reduces_only_by_the_mirrors_the_coarse_state_keeps(monkeypatch):
    """The fine model of a nested solve is put on the unknowns of the mirrors its start state
    keeps straight away: the reduction by the whole group, which that state breaks, is never
    built on the fine network."""
    built = []
    original = NetworkModel.mirror_dofmap

    def recording(model, group):
        built.append((edges_per_cell(model.network), len(group)))
        return original(model, group)

    monkeypatch.setattr(NetworkModel, "mirror_dofmap", recording)
    settings = SimulationSettings(nodes_per_cell=8, coarse_nodes_per_cell=4)
    nested = simulate(gaussian_initial(9), settings)
    assert nested.converged and nested.symmetry.endswith(
        "(coarse equilibrium keeps 4 of 8 mirrors)"
    )
    assert [size for k, size in built if k == 8] == [4]
    assert [size for k, size in built if k == 4] == [8, 4]  # the coarse continuation and escape


@pytest.mark.slow
def test_asymmetric_coarse_state_is_finished_on_the_mirrors_it_keeps():
    """The 18-rod initial Gaussian design ends on a symmetric saddle and leaves it, keeping 4 of
    the 8 mirrors; the finish works on the unknowns of those 4 and lands on the plain fine
    state (both report the same canonical mirror image of the broken state)."""
    design = gaussian_initial(9)
    plain = simulate(design, SimulationSettings(nodes_per_cell=16))
    assert plain.converged and "left it" in plain.symmetry
    for coarse in (2, 4):
        nested = simulate(
            design, SimulationSettings(nodes_per_cell=16, coarse_nodes_per_cell=coarse)
        )
        assert nested.converged and nested.stability.stable
        assert nested.symmetry.startswith("4-fold mirror symmetry")
        assert nested.symmetry.endswith("(coarse equilibrium keeps 4 of 8 mirrors)")
        assert "then left an unstable equilibrium" in nested.selection
        assert np.linalg.norm(nested.positions - plain.positions, axis=1).max() <= SAME
        assert sum(nested.energies.values()) == pytest.approx(sum(plain.energies.values()))


@pytest.mark.slow
@pytest.mark.parametrize("n", [9, 13])
def test_large_initial_designs_converge_nested_at_32(n):
    """The plain continuation of these designs runs out of Newton iterations at 32 edges per
    cell; nested from 4 edges per cell they converge to a stable state."""
    design = gaussian_initial(n)
    nested = simulate(design, SimulationSettings(nodes_per_cell=32, coarse_nodes_per_cell=4))
    assert nested.converged and nested.stability.stable, nested.reason
    assert nested.selection.startswith("branch of the coarse solve at 4 edges per cell")

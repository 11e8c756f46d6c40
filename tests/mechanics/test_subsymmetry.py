"""Subgroups of the mirror group, the part of a mode or state they keep, and the canonical
mirror image of a broken state."""

import numpy as np
import pytest

from gridshell.design.design import Design, paper_design
from gridshell.design.initial_guess import initial_genes
from gridshell.mechanics.network import gridshell_network
from gridshell.mechanics.prolongation import prolongate
from gridshell.mechanics.subsymmetry import (
    canonical_image,
    image,
    invariant_part,
    most_symmetric_descent,
    same_mirrors,
    stabiliser,
    subgroups,
)
from gridshell.mechanics.symmetry import symmetry_group
from gridshell.simulation import SimulationSettings, simulate
from gridshell.surfaces import paper_target


@pytest.fixture(scope="module")
def network():
    return gridshell_network(paper_design("hemisphere").layout, 2)


def _keys(subgroup):
    return {tuple(np.rint(g).astype(int).ravel()) for g, _ in subgroup}


def test_subgroups_of_the_square_and_rectangle_mirror_groups(network):
    """The symmetry group of a square grid (order 8, the dihedral group of the square) has 10
    subgroups: itself, three of order 4, five of order 2 and the identity; that of a
    rectangle (order 4) has 5. Each is closed under composition and starts with the identity."""
    group = symmetry_group(network)
    found = subgroups(group)
    assert [len(s) for s in found] == [8, 4, 4, 4, 2, 2, 2, 2, 2, 1]
    for subgroup in found:
        assert np.array_equal(subgroup[0][0], np.eye(3))
        keys = _keys(subgroup)
        for a, _ in subgroup:
            for b, _ in subgroup:
                assert tuple(np.rint(a @ b).astype(int).ravel()) in keys
    rectangle = symmetry_group(gridshell_network(paper_design("semi-ellipsoid").layout, 2))
    assert [len(s) for s in subgroups(rectangle)] == [4, 2, 2, 2, 1]


def test_invariant_part_is_a_projection_kept_by_the_subgroup(network):
    rng = np.random.default_rng(0)
    field = rng.standard_normal((network.n_nodes, 3))
    for subgroup in subgroups(symmetry_group(network)):
        part = invariant_part(field, subgroup)
        for element in subgroup:
            np.testing.assert_allclose(image(part, element), part, atol=1e-12)
        np.testing.assert_allclose(invariant_part(part, subgroup), part, atol=1e-12)
        assert len(stabiliser(network.rest_positions + 0.01 * part, subgroup, 1e-9)) == len(
            subgroup
        )


def test_most_symmetric_descent_keeps_the_largest_subgroup_of_a_mode(network):
    """A quadratic form with one negative direction, kept by the half turn and the two diagonal
    mirrors only: the descent found from a generic mix of it and positive directions keeps
    exactly those four mirrors and still curves down."""
    group = symmetry_group(network)
    diagonal = {(1, 0, 0, 0, 1, 0, 0, 0, 1), (-1, 0, 0, 0, -1, 0, 0, 0, 1)}
    diagonal |= {(0, 1, 0, 1, 0, 0, 0, 0, 1), (0, -1, 0, -1, 0, 0, 0, 0, 1)}
    keep = next(s for s in subgroups(group) if _keys(s) == diagonal)
    rng = np.random.default_rng(1)
    generic = rng.standard_normal((network.n_nodes, 3))
    unstable = invariant_part(generic, keep) - invariant_part(generic, group)
    unstable /= np.linalg.norm(unstable)

    def curvature(field):
        along = float(np.sum(field * unstable))
        return float(np.sum(field**2)) - 3.0 * along**2  # -2 along ``unstable``, +1 elsewhere

    direction = unstable + 0.3 * rng.standard_normal(unstable.shape) / np.sqrt(unstable.size)
    assert curvature(direction) < 0
    part, subgroup = most_symmetric_descent(direction, curvature, group)
    assert _keys(subgroup) == diagonal
    assert curvature(part) < 0


def test_same_mirrors_picks_the_elements_of_another_resolution(network):
    fine = symmetry_group(gridshell_network(paper_design("hemisphere").layout, 4))
    for subgroup in subgroups(symmetry_group(network)):
        matched = same_mirrors(fine, subgroup)
        assert _keys(matched) == _keys(subgroup)
        assert all(len(perm) == len(fine[0][1]) for _, perm in matched)


def test_canonical_image_is_one_of_the_images_and_the_same_for_all_of_them(network):
    group = symmetry_group(network)
    rng = np.random.default_rng(2)
    state = network.rest_positions + 0.05 * rng.standard_normal((network.n_nodes, 3))
    weights = network.node_lengths()
    chosen = canonical_image(state, group, weights)
    assert any(np.allclose(chosen, image(state, e)) for e in group)
    for element in group:
        np.testing.assert_allclose(
            canonical_image(image(state, element), group, weights), chosen, atol=1e-12
        )


def test_broken_state_is_the_same_at_two_and_four_edges_per_cell():
    """The 26-rod initial Gaussian design leaves its symmetric saddle at every resolution on the
    4 mirrors its most unstable mode keeps, and reports the same mirror image of the broken
    state: the state at 2 edges per cell, interpolated, is within 5 mm of the one at 4."""
    target = paper_target("gaussian")
    design = Design(target, 13, initial_genes(target, 13))
    results = {k: simulate(design, SimulationSettings(nodes_per_cell=k)) for k in (2, 4)}
    for result in results.values():
        assert result.converged and result.stability.stable
        assert "left it on 4-fold mirror symmetry" in result.symmetry
    coarse, fine = results[2], results[4]
    carried = prolongate(coarse.network, coarse.positions, fine.network)
    assert np.linalg.norm(carried - fine.positions, axis=1).max() < 5e-3
    kept = stabiliser(fine.positions, symmetry_group(fine.network), 1e-7)
    assert _keys(kept) == {
        (1, 0, 0, 0, 1, 0, 0, 0, 1),
        (-1, 0, 0, 0, -1, 0, 0, 0, 1),
        (0, 1, 0, 1, 0, 0, 0, 0, 1),
        (0, -1, 0, -1, 0, 0, 0, 0, 1),
    }  # the half turn and the two diagonal mirrors

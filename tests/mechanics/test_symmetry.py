"""Mirror-symmetry reduction: detected groups, and the same equilibrium as the full solve."""

import numpy as np
import pytest

from gridshell.design.design import paper_design
from gridshell.mechanics.centreline import CentrelineModel
from gridshell.mechanics.network import gridshell_network
from gridshell.mechanics.section import Section
from gridshell.mechanics.symmetry import symmetric_dofmap, symmetry_group
from gridshell.simulation import SimulationSettings, simulate


@pytest.mark.parametrize("name, order", [("hemisphere", 8), ("gaussian", 8), ("semi-ellipsoid", 4)])
def test_group_order(name, order):
    assert len(symmetry_group(gridshell_network(paper_design(name).layout, 2))) == order


def test_perturbed_network_has_no_symmetry():
    network = gridshell_network(paper_design("hemisphere").layout, 2)
    network.fixed_final[0, 0] += 1e-3  # one end moved: the mirrors no longer hold
    assert len(symmetry_group(network)) == 1


def test_dofmap_expands_to_symmetric_states():
    network = gridshell_network(paper_design("hemisphere").layout, 2)
    model = CentrelineModel(network, Section())
    group = symmetry_group(network)
    dofmap = symmetric_dofmap(network, model.free, group)
    assert dofmap.n_reduced * 6 < len(model.free)
    r = np.random.default_rng(0).standard_normal(dofmap.n_reduced)
    q = dofmap.expand(r, network.rest_positions.ravel().copy())
    x = q.reshape(-1, 3)
    for g, perm in group:
        assert np.allclose(x @ g.T, x[perm], atol=1e-12)
    assert np.allclose(dofmap.restrict(q), r)


@pytest.mark.parametrize("name", ["hemisphere", "paraboloid", "gaussian"])
def test_reduced_solve_equals_full_solve(name):
    design = paper_design(name)
    full = simulate(design, SimulationSettings(symmetry="none"))
    reduced = simulate(design)
    assert reduced.symmetry.startswith("8-fold") and full.symmetry == "none"
    assert np.abs(full.positions - reduced.positions).max() <= 1e-9
    assert reduced.stability.stable == full.stability.stable


def _reference_group(network, tol=1e-9):
    """The mirror group by the plain definition: nearest nodes by a KD-tree, elements and
    prescribed ends compared as sets."""
    from scipy.spatial import cKDTree

    from gridshell.mechanics.symmetry import CANDIDATES

    rest = network.rest_positions
    tol = tol * max(1.0, np.abs(rest).max())

    def elements(rows):
        return sorted((min(r[0], r[-1]), max(r[0], r[-1]), *r[1:-1]) for r in rows.tolist())

    fixed = {n: i for i, n in enumerate(network.fixed_nodes.tolist())}
    group = []
    for g in CANDIDATES:
        dist, perm = cKDTree(rest).query(rest @ g.T)
        if dist.max() > tol:
            continue
        if any(elements(perm[r]) != elements(r) for r in (network.edges, network.stencils)):
            continue
        images = [fixed.get(n, -1) for n in perm[network.fixed_nodes].tolist()]
        if min(images) < 0:
            continue
        if np.abs(network.fixed_final @ g.T - network.fixed_final[images]).max() <= tol:
            group.append((g, perm))
    return group


def _networks():
    from gridshell.design.design import Design
    from gridshell.design.initial_guess import initial_genes
    from gridshell.mechanics.network import single_rod_network
    from gridshell.surfaces import paper_target

    yield "single rod", single_rod_network([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 7)
    for name in ("hemisphere", "semi-ellipsoid", "paraboloid"):
        for k in (1, 3, 4):
            yield f"{name} 10 rods k={k}", gridshell_network(paper_design(name).layout, k)
    for name in ("gaussian", "semi-ellipsoid"):
        target = paper_target(name)
        layout = Design(target, 13, initial_genes(target, 13)).layout
        for k in (2, 5):
            yield f"{name} 26 rods k={k}", gridshell_network(layout, k)
        yield f"{name} 26 rods springs", gridshell_network(layout, 3, joint="spring")
    moved = gridshell_network(paper_design("gaussian").layout, 3)
    moved.fixed_final[2] += [1e-3, 0.0, 0.0]
    yield "gaussian, one end moved", moved
    bent = gridshell_network(paper_design("hemisphere").layout, 2)
    bent.rest_positions[bent.free_nodes[0]] += [1e-4, 0.0, 0.0]
    yield "hemisphere, one node moved", bent


@pytest.mark.parametrize("label, network", list(_networks()))
def test_group_equals_reference(label, network):
    """The class-matching group is the one the plain definition gives, node for node (incl.
    networks with coincident spring-joined nodes and broken symmetries)."""
    found, expected = symmetry_group(network), _reference_group(network)
    assert [g.tolist() for g, _ in found] == [g.tolist() for g, _ in expected], label
    for (_, perm), (_, want) in zip(found, expected, strict=True):
        assert np.array_equal(perm, want), label


def test_group_found_once_per_network():
    network = gridshell_network(paper_design("hemisphere").layout, 2)
    first, second = symmetry_group(network), symmetry_group(network)
    assert all(a[1] is b[1] for a, b in zip(first, second, strict=True))
    assert not first[1][1].flags.writeable
    assert len(symmetry_group(network, tol=1e-12)) == len(first)  # another tol: found anew

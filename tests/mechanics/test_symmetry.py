"""Mirror-symmetry reduction: detected groups, the map of positions and twist angles, and the
same equilibrium as the solve on all free DOFs (centreline and full model)."""

from dataclasses import replace

import numpy as np
import pytest

from gridshell.design.design import paper_design
from gridshell.mechanics.centreline import CentrelineModel
from gridshell.mechanics.energies.frames import material_frames
from gridshell.mechanics.full import FullModel
from gridshell.mechanics.mirror_images import node_matcher
from gridshell.mechanics.network import gridshell_network
from gridshell.mechanics.presets import rod_section
from gridshell.mechanics.section import Section
from gridshell.mechanics.symmetry import mirror_dofs, symmetric_dofmap, symmetry_group
from gridshell.simulation import SimulationSettings, simulate
from gridshell.simulation.simulate import force_tolerance
from gridshell.solvers.linalg import lowest_mode, single_threaded_blas
from gridshell.solvers.newton import NewtonSettings
from gridshell.solvers.stability import certify
from gridshell.solvers.static import StaticSettings, solve_static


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


# Full (twisting) model: twist angles map to the image edge's with the sign d det(g).

LATH = rod_section({"preset": "timber-lath"})
ELLIPSE = Section(radius_2=0.006)


def _twisted_state(model, rng, scale=0.003, twist=0.3):
    """A bent state without symmetry: the grid at 40 % of its actuation lifted into a dome,
    positions (m) and twist angles (rad) perturbed at random by ``scale`` and ``twist``."""
    network = model.network
    q = model.with_prescribed(
        np.concatenate([network.rest_positions.ravel(), np.zeros(network.n_edges)]), 0.4
    )
    x = model.positions(q)
    free = network.free_nodes
    x[free, 2] += 0.3 * (1 - x[free, 0] ** 2 - x[free, 1] ** 2)
    n_pos = model.n_position_dofs
    free_pos, free_twist = model.free[model.free < n_pos], model.free[model.free >= n_pos]
    q[free_pos] += scale * rng.standard_normal(len(free_pos))
    q[free_twist] += twist * rng.standard_normal(len(free_twist))
    return q


@pytest.mark.parametrize("section", [LATH, ELLIPSE], ids=["lath", "ellipse"])
def test_full_model_energy_is_mirror_invariant(section):
    """Each energy part and the gradient commute with the mirror map of positions and twist
    angles, at a state without symmetry; the map with the opposite twist sign changes the
    bending and twisting energies."""
    network = gridshell_network(paper_design("gaussian").layout, 2)
    model = FullModel(network, section)
    q = _twisted_state(model, np.random.default_rng(1))
    parts = model.energies(q)
    grad = model.evaluate(q, False)[1]
    n_pos = 3 * network.n_nodes
    for element in symmetry_group(network)[1:]:
        image = mirror_dofs(network, q, element)
        assert np.abs(image - q).max() > 1e-3  # a different state ...
        for part, energy in model.energies(image).items():  # ... with the same energy
            assert energy == pytest.approx(parts[part], rel=1e-12), part
        np.testing.assert_allclose(
            model.evaluate(image, False)[1],
            mirror_dofs(network, grad, element),
            rtol=0,
            atol=1e-10 * np.abs(grad).max(),
        )
        flipped = image.copy()
        flipped[n_pos:] *= -1
        wrong = model.energies(flipped)
        assert abs(wrong["twist"] / parts["twist"] - 1) > 1e-2
        assert abs(wrong["bend"] / parts["bend"] - 1) > 1e-4


def test_round_section_full_model_keeps_all_free_dofs():
    """The isotropic full model holds one twist angle per rod (a gauge a mirror moves onto
    another edge): no reduction, and the map refuses it."""
    network = gridshell_network(paper_design("hemisphere").layout, 2)
    model = FullModel(network, Section())
    result = simulate(paper_design("hemisphere"), SimulationSettings(model="full"))
    assert result.symmetry.startswith("none (round section in the full model")
    with pytest.raises(ValueError, match="not mirror invariant"):
        model.mirror_dofmap(symmetry_group(network))
    with pytest.raises(ValueError, match="reference directors"):
        symmetric_dofmap(network, model.free, symmetry_group(network))


def test_full_dofmap_expands_to_symmetric_states():
    """The reduced space holds exactly the mirror-invariant states: an expanded state equals
    its images; a random (non-symmetric) perturbation mostly lies outside it, its symmetric
    part inside; twist angles of edges that a mirror maps onto themselves with a sign change
    are not unknowns."""
    network = gridshell_network(paper_design("hemisphere").layout, 2)
    model = FullModel(network, LATH)
    group = symmetry_group(network)
    dofmap = model.mirror_dofmap(group)
    n_pos = 3 * network.n_nodes
    twist_unknowns = np.unique(dofmap.reduced[dofmap.full >= n_pos])
    assert 0 < len(twist_unknowns) < network.n_edges / 6
    rng = np.random.default_rng(2)
    template = _twisted_state(model, rng, 0.0, 0.0)
    q = dofmap.expand(rng.standard_normal(dofmap.n_reduced), template)
    for element in group:
        np.testing.assert_allclose(mirror_dofs(network, q, element), q, rtol=0, atol=1e-12)
    held = np.setdiff1d(model.free[model.free >= n_pos], dofmap.full)
    assert len(held) and np.all(q[held] == 0.0)  # rods in a mirror plane: no twist
    perturbation = np.zeros(model.n_dofs)
    perturbation[model.free] = rng.standard_normal(len(model.free))
    inside = dofmap.expand(dofmap.restrict(q + perturbation), template)
    outside = q + perturbation - inside
    assert np.linalg.norm(outside) > 0.8 * np.linalg.norm(perturbation)
    symmetric = sum(mirror_dofs(network, perturbation, e) for e in group) / len(group)
    np.testing.assert_allclose(
        dofmap.expand(dofmap.restrict(q + symmetric), template), q + symmetric, atol=1e-12
    )


@single_threaded_blas
def _full_solve(design, section, reduce: bool):
    """The static continuation of the full model on all free DOFs or on the reduction:
    (model, outcome with positions and twist angles)."""
    settings = SimulationSettings(section=section)
    network = gridshell_network(design.layout, 4)
    model = FullModel(network, section)
    if reduce:
        model.use_dofmap(model.mirror_dofmap(symmetry_group(network)))
    q0 = model.with_prescribed(
        np.concatenate([network.rest_positions.ravel(), np.zeros(network.n_edges)]), 0.0
    )
    weight = section.density * section.area * settings.bias_gravity
    newton = NewtonSettings(
        force_tol=force_tolerance(network, section, settings.force_rtol),
        max_iterations=settings.max_iterations,
    )
    static = StaticSettings(max_total_iterations=2000)
    bias = model.body_force(np.array([0.0, 0.0, weight]))
    return model, solve_static(model, q0, bias, static, newton)


CASES = [("hemisphere", LATH), ("gaussian", LATH), ("hemisphere", ELLIPSE)]
IDS = ["lath hemisphere", "lath gaussian", "ellipse hemisphere"]


@pytest.mark.parametrize("name, section", CASES, ids=IDS)
def test_reduced_full_model_solve_reaches_the_unreduced_equilibrium(name, section):
    """Positions, material directors m1 and material curvatures and twist rates of the reduced
    continuation equal the unreduced one's at 4 edges per cell, and the rods do twist. (The
    twist angles themselves are measured from reference frames transported along the path, so
    they differ where the two continuations took different steps; a rod may also have turned
    by an odd multiple of pi on one path, which its doubly symmetric section cannot tell.)"""
    design = paper_design(name)
    (model, full), (reduced_model, reduced) = (
        _full_solve(design, section, r) for r in (False, True)
    )
    assert full.converged and reduced.converged
    assert reduced_model.dofs.n_reduced * 7 < len(reduced_model.free)
    n_pos = model.n_position_dofs
    np.testing.assert_allclose(reduced.q[:n_pos], full.q[:n_pos], rtol=0, atol=1e-8)
    directors = [
        material_frames(m.a1, m.a2, o.q[n_pos:])[0]
        for m, o in ((model, full), (reduced_model, reduced))
    ]
    # a section symmetric about both axes has the same state with m1 -> -m1 on a whole rod
    sign = np.sign(np.einsum("ij,ij->i", *directors))
    for r in range(len(model.network.rods)):
        assert len(set(sign[model.network.edge_rod == r])) == 1
    np.testing.assert_allclose(directors[1], sign[:, None] * directors[0], rtol=0, atol=1e-8)
    (kappa, rate), (want_kappa, want_rate) = (
        reduced_model.curvatures(reduced.q),
        model.curvatures(full.q),
    )
    np.testing.assert_allclose(
        np.abs(kappa), np.abs(want_kappa), atol=1e-8 * np.abs(want_kappa).max()
    )
    np.testing.assert_allclose(rate, want_rate, rtol=0, atol=1e-8 * np.abs(want_rate).max())
    assert np.abs(model.curvatures(full.q)[1]).max() > 1e-2  # twist rate, rad/m
    assert model.energies(full.q)["twist"] > 0


def test_certificate_sees_the_asymmetric_modes_the_reduction_cannot():
    """At the lath Gaussian's symmetric equilibrium the most unstable modes of the Hessian on
    all free DOFs lie outside the reduced space and curve down more steeply than any reduced
    direction: the certificate, taken on all free DOFs, sees them."""
    model, outcome = _full_solve(paper_design("gaussian"), LATH, True)
    _, _, blocks = model.evaluate(outcome.q, True)
    reduced = model.assembler.hessian(blocks)
    reduced = reduced.toarray() if hasattr(reduced, "toarray") else np.asarray(reduced)
    scale = 1 / np.sqrt(np.bincount(model.dofs.reduced, weights=model.dofs.coef**2))
    reduced_lowest = np.linalg.eigvalsh(scale[:, None] * reduced * scale[None, :])[0]
    hessian = model.free_system(outcome.q)
    assert not certify(hessian).stable
    lowest, vector = lowest_mode(hessian)
    assert lowest < 1.01 * reduced_lowest < 0
    mode = np.zeros(model.n_dofs)
    mode[model.free] = vector
    inside = model.dofs.expand(model.dofs.restrict(mode), np.zeros(model.n_dofs))
    assert np.linalg.norm(mode - inside) > 0.99 * np.linalg.norm(mode)


@pytest.mark.parametrize("name, section", CASES, ids=IDS)
def test_reduced_full_model_simulation_equals_unreduced(name, section):
    """simulate(): same equilibrium (node positions, stresses), same certificate on all free
    DOFs, also where the symmetric equilibrium is left for a stable one (lath Gaussian)."""
    design = paper_design(name)
    settings = SimulationSettings(section=section, static=StaticSettings(max_total_iterations=2000))
    full = simulate(design, replace(settings, symmetry="none"))
    reduced = simulate(design, settings)
    assert reduced.model == full.model == "full"
    assert reduced.symmetry.startswith("8-fold mirror symmetry") and full.symmetry.startswith(
        "none"
    )
    assert full.converged and reduced.converged
    assert reduced.stability == full.stability and reduced.stability.stable
    assert reduced.n_free == full.n_free
    np.testing.assert_allclose(reduced.positions, full.positions, rtol=0, atol=1e-8)
    for part in ("axial", "bending", "shear"):
        expected = getattr(full.stresses, part)
        np.testing.assert_allclose(
            getattr(reduced.stresses, part), expected, rtol=0, atol=1e-6 * np.abs(expected).max()
        )


def test_coincident_nodes_are_not_merged_by_a_mirror():
    """Where nodes coincide (spring joints) the matcher falls back on nearest nodes, which sends
    coincident nodes onto one node: no permutation, so no mirror (the identity included) is
    taken for a symmetry there."""
    rest = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    match = node_matcher(rest, 1e-9)
    assert match(np.eye(3)) is None
    assert match(np.diag([-1.0, 1.0, 1.0])) is None
    np.testing.assert_array_equal(node_matcher(rest[1:], 1e-9)(np.eye(3)), [0, 1, 2])

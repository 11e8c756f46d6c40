"""Hessian assembly: the numba scatter against a plain sort-and-bincount assembly, and the band
Newton factorises against the CSC matrix of the same Hessian."""

import numpy as np
import pytest
from scipy.sparse import coo_matrix

import gridshell.solvers.assembly as assembly
from gridshell.design.design import paper_design
from gridshell.mechanics.centreline import CentrelineModel
from gridshell.mechanics.full import FullModel
from gridshell.mechanics.network import gridshell_network
from gridshell.mechanics.section import Section
from gridshell.mechanics.symmetry import symmetric_dofmap, symmetry_group
from gridshell.solvers.assembly import DofAssembler, scatter_gradient
from gridshell.solvers.banded import SymmetricBand
from gridshell.solvers.dofmap import DofMap


@pytest.fixture(scope="module")
def network():
    return gridshell_network(paper_design("hemisphere").layout, nodes_per_cell=8)


def _state(model, seed=0):
    rng = np.random.default_rng(seed)
    q = np.zeros(model.n_dofs)
    q[: model.n_position_dofs] = model.network.rest_positions.ravel()
    q = model.with_prescribed(q, 0.5)
    q[model.free] += 0.01 * rng.standard_normal(len(model.free))
    return q


def _reference(n_dofs, dofmap, element_dofs, blocks, diagonal):
    """The Hessian over the unknowns the straightforward way: every entry (row, col, weight
    * value), summed by scipy (the sums follow the entries' order, as bincount's do)."""
    local = np.full(n_dofs, -1)
    local[dofmap.full] = dofmap.reduced
    coef = np.zeros(n_dofs)
    coef[dofmap.full] = dofmap.coef
    rows, cols, values = [], [], []
    for dofs, block in zip(element_dofs, blocks, strict=True):
        d = dofs.shape[1]
        r, c = np.repeat(dofs, d, axis=1).ravel(), np.tile(dofs, (1, d)).ravel()
        rows.append(local[r]), cols.append(local[c])
        values.append(block.reshape(-1) * (coef[r] * coef[c]))
    rows.append(dofmap.reduced), cols.append(dofmap.reduced)
    values.append(diagonal[dofmap.full] * dofmap.coef**2)
    rows, cols, values = map(np.concatenate, (rows, cols, values))
    keep = (rows >= 0) & (cols >= 0)
    n = dofmap.n_reduced
    key = cols[keep] * n + rows[keep]
    unique, slot = np.unique(key, return_inverse=True)
    data = np.bincount(slot, weights=values[keep], minlength=len(unique))
    return coo_matrix((data, (unique % n, unique // n)), shape=(n, n)).toarray()


def _models(network):
    centreline = CentrelineModel(network, Section())
    symmetric = CentrelineModel(network, Section())
    symmetric.use_dofmap(symmetric_dofmap(network, symmetric.free, symmetry_group(network)))
    return {
        "centreline": centreline,
        "symmetry-reduced": symmetric,
        "full": FullModel(network, Section(radius_2=0.006)),
    }


@pytest.mark.parametrize("kind", ["centreline", "symmetry-reduced", "full"])
def test_assembly_equals_the_reference_sum_exactly(network, kind):
    model = _models(network)[kind]
    q = _state(model)
    _, _, blocks = model.evaluate(q, True)
    diagonal = np.random.default_rng(2).uniform(1.0, 2.0, model.n_dofs)
    expected = _reference(model.n_dofs, model.dofs, model.element_dofs, blocks, diagonal)
    hessian = model.assembler.hessian(blocks, diagonal)
    dense = hessian.toarray() if hasattr(hessian, "toarray") else hessian
    assert np.abs(expected).max() > 0
    np.testing.assert_array_equal(dense, expected)


@pytest.mark.parametrize("kind", ["centreline", "symmetry-reduced", "full"])
def test_band_system_is_the_hessian(network, kind):
    model = _models(network)[kind]
    q = _state(model, 1)
    _, _, blocks = model.evaluate(q, True)
    diagonal = np.random.default_rng(3).uniform(1.0, 2.0, model.n_dofs)
    system = model.assembler.system(blocks, diagonal)
    hessian = model.assembler.hessian(blocks, diagonal)
    dense = hessian.toarray() if hasattr(hessian, "toarray") else hessian
    assert isinstance(system, SymmetricBand)
    scale = np.abs(dense).max()
    # element blocks are symmetric to round-off; the band keeps one triangle of each pair
    np.testing.assert_allclose(system.toarray(), dense, rtol=0, atol=1e-14 * scale)
    csc = system.tocsc()
    assert (csc != 0).sum() <= csc.nnz  # explicit zeros kept: the pattern of hessian()
    expected = model.assembler.hessian(blocks, diagonal)
    if hasattr(expected, "indices"):
        np.testing.assert_array_equal(csc.indices, expected.indices)
        np.testing.assert_array_equal(csc.indptr, expected.indptr)
    np.testing.assert_allclose(csc.toarray(), dense, rtol=0, atol=1e-14 * scale)
    v = np.random.default_rng(4).standard_normal(dense.shape[0])
    np.testing.assert_allclose(system @ v, dense @ v, rtol=0, atol=1e-13 * scale * np.abs(v).sum())
    np.testing.assert_array_equal(system.diagonal(), np.diag(system.toarray()))


def test_band_order_narrows_the_full_model(network):
    """Twist DOFs are numbered after all positions, so in the given order the full model's
    Hessian is as wide as the network; the reordered band is a few nodes wide."""
    model = FullModel(network, Section(radius_2=0.006))
    _, _, blocks = model.evaluate(_state(model), True)
    system = model.assembler.system(blocks)
    rows, cols = model.assembler.hessian(blocks).nonzero()
    natural = np.abs(rows - cols).max()
    assert system.bandwidth < natural / 10
    assert not np.array_equal(system.perm, np.arange(len(system.perm)))


def test_too_wide_a_band_falls_back_to_the_sparse_matrix(network, monkeypatch):
    model = CentrelineModel(network, Section())
    _, _, blocks = model.evaluate(_state(model), True)
    monkeypatch.setattr(assembly, "BAND_WORK_LIMIT", 0.0)
    fresh = DofAssembler(model.n_dofs, DofMap.identity(model.free), model.element_dofs)
    system = fresh.system(blocks)
    assert not isinstance(system, SymmetricBand)
    np.testing.assert_array_equal(system.toarray(), model.assembler.hessian(blocks).toarray())


def test_gradient_scatter_equals_bincount_exactly(network):
    model = FullModel(network, Section(radius_2=0.006))
    rng = np.random.default_rng(5)
    dofs = model.element_dofs
    grads = [rng.standard_normal(d.shape) for d in dofs]
    expected = np.zeros(model.n_dofs)
    for d, g in zip(dofs, grads, strict=True):
        expected += np.bincount(d.ravel(), weights=g.ravel(), minlength=model.n_dofs)
    np.testing.assert_array_equal(scatter_gradient(model.n_dofs, dofs, grads), expected)


@pytest.mark.parametrize("kind", ["centreline", "symmetry-reduced", "full"])
def test_band_is_the_lower_triangle_of_the_reference_sum_exactly(network, kind):
    """Each band entry sums the same values in the same order as the reference assembly."""
    model = _models(network)[kind]
    _, _, blocks = model.evaluate(_state(model, 6), True)
    diagonal = np.random.default_rng(7).uniform(1.0, 2.0, model.n_dofs)
    expected = _reference(model.n_dofs, model.dofs, model.element_dofs, blocks, diagonal)
    system = model.assembler.system(blocks, diagonal)
    permuted = expected[np.ix_(system.perm, system.perm)]
    n, width = len(permuted), system.bandwidth
    band = np.zeros_like(system.band)
    for k in range(width + 1):
        band[k, : n - k] = np.diagonal(permuted, -k)
    assert np.abs(np.triu(permuted, width + 1)).max(initial=0.0) == 0.0
    np.testing.assert_array_equal(system.band, band)


def test_back_on_all_free_dofs_the_free_assembler_serves_again(network):
    model = CentrelineModel(network, Section())
    free = model.assembler
    model.use_dofmap(symmetric_dofmap(network, model.free, symmetry_group(network)))
    assert model.assembler is not free
    model.use_dofmap(DofMap.identity(model.free))
    assert model.assembler is free
    scaled = DofMap(
        model.free, np.arange(len(model.free)), np.full(len(model.free), 2.0), len(model.free)
    )
    model.use_dofmap(scaled)
    assert model.assembler is not free and model.assembler.dofmap is scaled


def test_dofmap_refuses_unknowns_of_the_wrong_size():
    from gridshell.solvers.dofmap import DofMap

    dofmap = DofMap(np.array([0, 2]), np.array([0, 0]), np.array([1.0, -1.0]), 1)
    np.testing.assert_array_equal(dofmap.expand(np.array([2.0]), np.zeros(3)), [2.0, 0.0, -2.0])
    with pytest.raises(ValueError, match="expected 1 unknowns and at least 3 DOFs"):
        dofmap.expand(np.array([1.0, 2.0]), np.zeros(3))
    with pytest.raises(ValueError, match="got \\(1,\\) unknowns and 2 DOFs"):
        dofmap.expand(np.array([1.0]), np.zeros(2))


def test_graph_pattern_is_scipys_csr_of_the_arcs_and_gives_its_order():
    """Sorted rows, repeated arcs once, empty rows kept; the ordering without format checks is
    scipy's reverse Cuthill-McKee of the same matrix."""
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    rng = np.random.default_rng(3)
    n = 40
    i, j = rng.integers(0, n - 3, 300), rng.integers(0, n - 3, 300)  # 3 isolated nodes
    i, j = np.concatenate([i, j, i[:50]]), np.concatenate([j, i, j[:50]])  # symmetric, repeats
    indptr, indices = assembly.graph_pattern(n, i, j)
    reference = coo_matrix((np.ones(len(i)), (i, j)), shape=(n, n)).tocsr()
    assert indptr.dtype == indices.dtype == np.int32
    np.testing.assert_array_equal(indptr, reference.indptr)
    np.testing.assert_array_equal(indices, reference.indices)
    np.testing.assert_array_equal(
        assembly.reverse_cuthill_mckee_of(indptr, indices, n),
        reverse_cuthill_mckee(reference, symmetric_mode=True),
    )

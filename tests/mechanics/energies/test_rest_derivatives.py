"""Mixed second derivatives d(gradient)/d(rest length) and d(gradient)/d(Voronoi length) of the
stretching and bending kernels, and the model's sparse matrices of them, against central
differences of the existing gradients."""

import dataclasses

import numpy as np
import pytest

from gridshell.design.design import paper_design
from gridshell.mechanics.centreline import CentrelineModel
from gridshell.mechanics.energies.bending import bend_batch, bend_voronoi_derivatives
from gridshell.mechanics.energies.stretching import (
    stretch_batch,
    stretch_rest_length_derivatives,
)
from gridshell.mechanics.network import gridshell_network
from gridshell.mechanics.network_derivatives import gradient_rest_derivatives
from gridshell.mechanics.section import Section


def _polyline(rng, n_nodes):
    X = np.cumsum(rng.normal(size=(n_nodes, 3)), axis=0)
    nodes = np.arange(n_nodes)
    edges = np.stack([nodes[:-1], nodes[1:]], axis=1)
    triplets = np.stack([nodes[:-2], nodes[1:-1], nodes[2:]], axis=1)
    return X, edges, triplets


def _columnwise_difference(grad_of, values, h):
    """(k, d) central differences d grad_k / d values_k (element k's gradient depends on its
    own rest quantity only)."""
    plus, minus = values * (1 + h), values * (1 - h)
    return (grad_of(plus) - grad_of(minus)) / (2 * h * values)[:, None]


@pytest.mark.parametrize("ratio", [0.6, 1.0, 1.7])
def test_stretch_rest_length_derivative_matches_gradient_differences(ratio):
    rng = np.random.default_rng(3)
    X, edges, _ = _polyline(rng, 8)
    rest = np.linalg.norm(X[1:] - X[:-1], axis=1) / ratio
    EA = rng.uniform(1e3, 1e5, size=len(edges))
    exact = stretch_rest_length_derivatives(X, edges, rest, EA)
    fd = _columnwise_difference(lambda r: stretch_batch(X, edges, r, EA, False)[1], rest, 1e-6)
    np.testing.assert_allclose(exact, fd, rtol=1e-7, atol=1e-9 * np.abs(exact).max())


def test_stretch_rest_length_derivative_is_closed_form():
    x0, x1, rest, EA = np.zeros(3), np.array([0.0, 0.0, 1.5]), 1.2, 7.0
    row = stretch_rest_length_derivatives(
        np.stack([x0, x1]), np.array([[0, 1]]), np.array([rest]), np.array([EA])
    )[0]
    t = np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(row, -EA * 1.5 / rest**2 * np.concatenate([-t, t]), rtol=1e-15)


def test_bend_voronoi_derivative_matches_gradient_differences():
    rng = np.random.default_rng(4)
    X, _, triplets = _polyline(rng, 9)
    voronoi = rng.uniform(0.3, 1.5, size=len(triplets))
    EI = rng.uniform(0.5, 3.0, size=len(triplets))
    exact = bend_voronoi_derivatives(X, triplets, voronoi, EI)
    fd = _columnwise_difference(lambda v: bend_batch(X, triplets, v, EI, False)[1], voronoi, 1e-6)
    np.testing.assert_allclose(exact, fd, rtol=1e-7, atol=1e-9 * np.abs(exact).max())


def test_model_rest_derivatives_match_differences_of_the_model_gradient():
    """Columns of the model's sparse matrices against central differences of the assembled
    gradient when one edge's rest length (one stencil's Voronoi length) changes."""
    network = gridshell_network(paper_design("gaussian").layout, nodes_per_cell=2)
    rng = np.random.default_rng(5)
    model = CentrelineModel(network, Section())
    q = network.rest_positions.ravel() + 0.02 * rng.standard_normal(model.n_dofs)
    d_length, d_voronoi = gradient_rest_derivatives(model, q)
    assert d_length.shape == (model.n_dofs, network.n_edges)
    assert d_voronoi.shape == (model.n_dofs, len(network.stencils))
    for field, matrix in (("rest_lengths", d_length), ("voronoi_lengths", d_voronoi)):
        values = getattr(network, field)
        for k in rng.choice(len(values), 5, replace=False):
            h = 1e-6 * values[k]
            grads = []
            for sign in (1, -1):
                moved = values.copy()
                moved[k] += sign * h
                shifted = CentrelineModel(dataclasses.replace(network, **{field: moved}), Section())
                grads.append(shifted.evaluate(q, False)[1])
            fd = (grads[0] - grads[1]) / (2 * h)
            column = matrix[:, [k]].toarray().ravel()
            assert np.abs(column - fd).max() <= 1e-6 * np.abs(column).max(), (field, k)

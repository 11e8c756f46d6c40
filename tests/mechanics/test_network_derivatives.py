"""Rest-geometry derivatives of gridshell networks against central differences of rebuilt
networks, and the topology margins against where rebuilt networks really change."""

import numpy as np
import pytest

from gridshell.design.design import Design, paper_design
from gridshell.design.layout_derivatives import layout_derivatives
from gridshell.mechanics.network import gridshell_network
from gridshell.mechanics.network_derivatives import rest_derivatives, topology_margins

CASES = [
    ("hemisphere", 4, "shared"),
    ("hemisphere", 32, "shared"),
    ("gaussian", 4, "spring"),
    ("gaussian", 32, "shared"),
    ("semi-ellipsoid", 4, "shared"),  # asymmetric: 12 genes
]


def _network(design, nodes_per_cell, joint="shared"):
    return gridshell_network(design.layout, nodes_per_cell, 0.05, joint)


def _moved(design, i, step):
    genes = design.genes.copy()
    genes[i] += step
    return Design(design.target, design.n, genes)


def _same_topology(a, b):
    return a.n_nodes == b.n_nodes and np.array_equal(a.edges, b.edges)


@pytest.mark.parametrize("name, nodes_per_cell, joint", CASES)
def test_rest_derivatives_match_rebuilt_networks(name, nodes_per_cell, joint):
    design = paper_design(name)
    network = _network(design, nodes_per_cell, joint)
    exact = rest_derivatives(network, layout_derivatives(design))
    h = 1e-6
    for i, gene in enumerate(design.gene_names):
        plus, minus = (_network(_moved(design, i, s * h), nodes_per_cell, joint) for s in (1, -1))
        assert _same_topology(plus, network) and _same_topology(minus, network), gene
        for field, ours in (
            ("rest_positions", exact.positions),
            ("rest_lengths", exact.rest_lengths),
            ("voronoi_lengths", exact.voronoi_lengths),
            ("fixed_final", exact.fixed_final),
            ("rod_rest_ends", exact.rod_rest_ends),
        ):
            fd = (getattr(plus, field) - getattr(minus, field)) / (2 * h)
            np.testing.assert_allclose(ours[..., i], fd, rtol=0, atol=1e-8, err_msg=gene + field)


@pytest.mark.parametrize("name, nodes_per_cell, joint", CASES)
def test_margins_predict_where_the_network_changes(name, nodes_per_cell, joint):
    """Half the margin away the network is the same; 1.5 margins away (towards the event) it
    is not."""
    design = paper_design(name)
    network = _network(design, nodes_per_cell, joint)
    d = layout_derivatives(design)
    margins = topology_margins(network, d, nodes_per_cell, 0.05)
    assert np.isfinite(margins.margins).any()
    for i, (margin, event) in enumerate(zip(margins.margins, margins.events, strict=True)):
        if not np.isfinite(margin):
            assert event == "none"
            continue
        gene = design.gene_names[i]
        inside = [
            _network(_moved(design, i, s * 0.5 * margin), nodes_per_cell, joint) for s in (1, -1)
        ]
        assert all(_same_topology(n, network) for n in inside), (gene, margin, event)
        beyond = [
            _network(_moved(design, i, s * 1.5 * margin), nodes_per_cell, joint) for s in (1, -1)
        ]
        assert not all(_same_topology(n, network) for n in beyond), (gene, margin, event)


def test_the_32_edge_hemisphere_sits_next_to_a_topology_change():
    """Where it is: theta_x2 of the Table 2 hemisphere at 32 edges per cell lies about 1e-5 rad
    from the end of rod x2 getting one edge fewer (its stub is 35.0035 edges long)."""
    design = paper_design("hemisphere")
    network = _network(design, 32)
    margins = topology_margins(network, layout_derivatives(design), 32, 0.05)
    i = design.gene_names.index("theta_x2")
    assert 5e-6 < margins.margins[i] < 2e-5
    assert "x2" in margins.events[i] and "36 -> 35 edges" in margins.events[i]


def test_networks_of_another_layout_or_resolution_are_refused():
    design = paper_design("hemisphere")
    d = layout_derivatives(design)
    with pytest.raises(ValueError, match="not built from this layout"):
        rest_derivatives(_network(paper_design("gaussian"), 4), d)
    with pytest.raises(ValueError, match="nodes_per_cell=8"):
        topology_margins(_network(design, 4), d, 8, 0.05)

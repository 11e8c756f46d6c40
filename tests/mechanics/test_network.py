"""Rod networks of gridshell layouts: elements along the rods and the nodes between crossings."""

import itertools

import numpy as np
import pytest

from gridshell.design.design import Design, paper_design
from gridshell.design.initial_guess import initial_genes
from gridshell.mechanics.network import gridshell_network
from gridshell.surfaces import paper_target


def _layouts():
    for name in ("hemisphere", "semi-ellipsoid"):
        yield f"{name} 10 rods", paper_design(name).layout
    target = paper_target("gaussian")
    yield "gaussian 26 rods", Design(target, 13, initial_genes(target, 13)).layout


@pytest.mark.parametrize("joint", ["shared", "spring"])
@pytest.mark.parametrize("nodes_per_cell", [1, 3, 4])
@pytest.mark.parametrize("label, layout", list(_layouts()))
def test_elements_follow_the_rods(label, layout, nodes_per_cell, joint):
    """Edges join consecutive nodes of each rod; a stencil is (previous, node, next) of a rod
    and its two edges are the ones on either side of its node."""
    net = gridshell_network(layout, nodes_per_cell, joint=joint)
    edges = np.concatenate([np.stack([r[:-1], r[1:]], axis=1) for r in net.rods])
    stencils = np.concatenate([np.stack([r[:-2], r[1:-1], r[2:]], axis=1) for r in net.rods])
    assert np.array_equal(net.edges, edges) and np.array_equal(net.stencils, stencils)
    assert np.array_equal(
        net.edge_rod, np.repeat(np.arange(len(net.rods)), [len(r) - 1 for r in net.rods])
    )
    assert np.array_equal(
        net.stencil_rod, np.repeat(np.arange(len(net.rods)), [len(r) - 2 for r in net.rods])
    )
    assert np.array_equal(net.edges[net.stencil_edges[:, 0]], net.stencils[:, :2])
    assert np.array_equal(net.edges[net.stencil_edges[:, 1]], net.stencils[:, 1:])
    assert all(a.dtype == np.int64 for a in (net.edges, net.stencils, net.stencil_edges))


@pytest.mark.parametrize("nodes_per_cell", [1, 2, 5])
@pytest.mark.parametrize("label, layout", list(_layouts()))
def test_nodes_between_stations_are_equally_spaced(label, layout, nodes_per_cell):
    """Between two stations (crossings, ends) a rod has ceil(gap / edge) edges (edge = cell /
    nodes_per_cell) and its nodes are exactly np.linspace of the two station coordinates."""
    net = gridshell_network(layout, nodes_per_cell)
    stations = set(net.crossing_nodes.tolist()) | set(net.fixed_nodes.tolist())
    d_x, d_y = layout.spacing
    for rod, nodes in zip(layout.rods, net.rods, strict=True):
        along = net.rest_positions[nodes, rod.axis]
        assert np.all(net.rest_positions[nodes, 1 - rod.axis] == rod.offset)
        at = [i for i, n in enumerate(nodes.tolist()) if n in stations]
        assert at[0] == 0 and at[-1] == len(nodes) - 1
        edge = (d_y if rod.axis == 0 else d_x) / nodes_per_cell
        for i0, i1 in itertools.pairwise(at):
            gap = along[i1] - along[i0]
            assert i1 - i0 == max(1, int(np.ceil(gap / edge - 1e-9)))
            assert np.array_equal(
                along[i0 : i1 + 1], np.linspace(along[i0], along[i1], i1 - i0 + 1)
            )

"""Genes <-> gridshell geometry (section 2): spacings, round trips, mirroring, bad input."""

import numpy as np
import pytest

from gridshell.design.design import Design, paper_design
from gridshell.design.genes import decode, encode, gene_count, gene_names, rods_per_direction
from gridshell.design.initial_guess import initial_genes
from gridshell.surfaces import paper_target

PAPER_TARGETS = ["hemisphere", "paraboloid", "gaussian", "semi-ellipsoid"]


@pytest.mark.parametrize(
    "name, expected",
    [
        ("hemisphere", (0.2279, 0.2279)),
        ("paraboloid", (0.1944, 0.1944)),
        ("semi-ellipsoid", (0.1451, 0.2337)),
    ],
)
def test_table2_spacings_match_paper(name, expected, paper):
    d_x, d_y = paper_design(name).layout.spacing
    assert round(d_x, 4) == expected[0]
    assert round(d_y, 4) == expected[1]


def test_gene_counts_follow_paper(paper):
    counts = paper["ga"]["genes_per_case"]
    assert gene_count(5, True) == counts["symmetric_10_rods"]
    assert gene_count(5, False) == counts["asymmetric_10_rods"]
    for rods in (14, 18, 22, 26):
        assert gene_count(rods_per_direction(rods), True) == counts[f"symmetric_{rods}"]
    assert gene_names(5, False) == paper["table2_optimal_chromosomes"]["gene_order_asymmetric"]
    assert gene_names(5, True) == paper["table2_optimal_chromosomes"]["gene_order_symmetric"]


@pytest.mark.parametrize(
    "n, symmetric",
    [(5, True), (7, True), (9, True), (11, True), (13, True), (5, False), (7, False)],
)
def test_genes_round_trip(n, symmetric):
    target = paper_target("hemisphere" if symmetric else "semi-ellipsoid")
    rng = np.random.default_rng(n)
    genes = initial_genes(target, n) * (1 + 0.02 * rng.standard_normal(gene_count(n, symmetric)))
    quarter = decode(genes, n, symmetric)
    assert np.allclose(encode(quarter, symmetric), genes, rtol=0, atol=1e-15)
    # equal spacing (GC2) holds by construction
    assert np.allclose(quarter.x_offsets(), np.arange(quarter.h) * quarter.spacing_x)
    assert np.allclose(quarter.y_offsets(), np.arange(quarter.h) * quarter.spacing_y)


@pytest.mark.parametrize("rods", [10, 14, 18, 22, 26])
def test_symmetric_y_rods_mirror_x_rods(rods):
    n = rods_per_direction(rods)
    target = paper_target("gaussian")
    layout = Design(target, n, initial_genes(target, n)).layout

    def swap(p):
        return p[..., ::-1]

    x_rods, y_rods = layout.rods[:n], layout.rods[n:]
    assert len(layout.rods) == rods
    for rx, ry in zip(x_rods, y_rods, strict=True):
        assert ry.axis == 1 and rx.axis == 0
        assert np.allclose(swap(rx.footprint_ends), ry.footprint_ends, atol=1e-14)
        assert np.allclose(swap(rx.final_ends), ry.final_ends, atol=1e-14)
    # every final end lies on the boundary circle
    ends = np.concatenate([r.final_ends for r in layout.rods])
    assert np.allclose(np.hypot(ends[:, 0], ends[:, 1]), target.a)


def test_layout_mirrors_into_four_quadrants():
    layout = paper_design("semi-ellipsoid").layout
    x_rods = layout.rods[:5]
    offsets = [r.offset for r in x_rods]
    assert np.allclose(offsets, -np.array(offsets[::-1]))
    for r in layout.rods:
        assert np.allclose(
            r.footprint_ends[0], r.footprint_ends[1] * np.where(np.arange(2) == r.axis, -1, 1)
        )
        # final ends lie on the ellipse
        a, b = layout.boundary
        assert np.allclose((r.final_ends[:, 0] / a) ** 2 + (r.final_ends[:, 1] / b) ** 2, 1.0)
    # crossings lie on both rods
    for (ix, iy), p in zip(layout.crossings, layout.crossing_points, strict=True):
        assert p[1] == layout.rods[ix].offset and p[0] == layout.rods[iy].offset


def test_final_angle_readings_differ_only_on_ellipses():
    for name in ("hemisphere", "semi-ellipsoid"):
        polar = paper_design(name, "polar").layout
        param = paper_design(name, "parametric").layout
        same = all(
            np.allclose(p.final_ends, q.final_ends)
            for p, q in zip(polar.rods, param.rods, strict=True)
        )
        assert same == (name == "hemisphere")


@pytest.mark.parametrize("rods", [8, 9, 12, 4, 0, -10, 2.5, True])
def test_bad_rod_counts_are_named(rods):
    with pytest.raises(ValueError, match=str(rods) if not isinstance(rods, bool) else "True"):
        rods_per_direction(rods)


@pytest.mark.parametrize("n", [3, 4, 6, 1])
def test_bad_rods_per_direction_are_named(n):
    with pytest.raises(ValueError, match=f"got {n}"):
        Design(paper_target("hemisphere"), n, np.zeros(6))


def test_wrong_gene_count_names_expected_genes():
    with pytest.raises(ValueError, match=r"needs 6 genes \(R_x1, R_x2, theta_x2.*got 5"):
        Design(paper_target("hemisphere"), 5, np.ones(5))
    with pytest.raises(ValueError, match="needs 12 genes"):
        Design(paper_target("semi-ellipsoid"), 5, np.ones(6))


def test_non_finite_genes_are_named():
    genes = np.array(paper_design("hemisphere").genes)
    genes[3] = np.nan
    with pytest.raises(ValueError, match="theta_x3=nan"):
        Design(paper_target("hemisphere"), 5, genes)
    genes[3] = np.inf
    with pytest.raises(ValueError, match="theta_x3=inf"):
        Design(paper_target("hemisphere"), 5, genes)


def test_unknown_final_angle_reading():
    with pytest.raises(ValueError, match="'eccentric'"):
        paper_design("hemisphere", "eccentric")

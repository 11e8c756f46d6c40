"""Layout derivatives with respect to the genes: closed forms of the Table 2 hemisphere, the
stencil's accuracy on an asymmetric design, and the refusal where the crossings change."""

import numpy as np
import pytest

from gridshell.design.design import Design, paper_design
from gridshell.design.layout_derivatives import TopologyChangeError, layout_derivatives


def _column(d, name):
    return d.gene_names.index(name)


def test_hemisphere_derivatives_match_closed_forms():
    design = paper_design("hemisphere")
    _, R2, t2, t3, F2, _ = design.genes
    d = layout_derivatives(design)
    labels = [rod.label for rod in d.layout.rods]
    spacing = R2 * np.sin(t2)
    expected = {  # (quantity, rod or None, gene) -> derivative
        ("spacing", None, "R_x2"): np.sin(t2),
        ("spacing", None, "theta_x2"): R2 * np.cos(t2),
        ("half_lengths", "x1", "R_x1"): 1.0,
        ("half_lengths", "x2+", "theta_x2"): -R2 * np.sin(t2),
        ("offsets", "x3+", "R_x2"): 2 * np.sin(t2),
        ("offsets", "y3-", "theta_x2"): -2 * R2 * np.cos(t2),
        ("half_lengths", "x3+", "R_x2"): 2 * np.sin(t2) / np.tan(t3),
        ("half_lengths", "x3-", "theta_x3"): -2 * spacing / np.sin(t3) ** 2,
        ("half_lengths", "y3+", "theta_x2"): 2 * R2 * np.cos(t2) / np.tan(t3),
    }
    for (quantity, rod, gene), value in expected.items():
        array = getattr(d, quantity)
        row = array[0] if rod is None else array[labels.index(rod)]
        assert row[_column(d, gene)] == pytest.approx(value, rel=1e-10), (quantity, rod, gene)
    r = design.target.a
    end = d.final_ends[labels.index("x2+"), 1, :, _column(d, "theta_Fx2")]
    np.testing.assert_allclose(end, [-r * np.sin(F2), r * np.cos(F2)], rtol=1e-10)
    assert np.all(d.offsets[labels.index("x1")] == 0.0)  # the central rod stays on the axis
    assert np.all(d.half_lengths[labels.index("x1"), 1:] == 0.0)


def test_stencil_agrees_with_a_two_point_difference_of_another_step():
    """Two independent differences of the asymmetric semi-ellipsoid layout agree to 1e-9: the
    fourth-order stencil's error is far below that of any check downstream."""
    design = paper_design("semi-ellipsoid")
    d = layout_derivatives(design)
    h = 1e-6
    for i in range(len(design.genes)):
        layouts = []
        for sign in (1, -1):
            genes = design.genes.copy()
            genes[i] += sign * h
            layouts.append(Design(design.target, design.n, genes).layout)
        plus, minus = layouts
        for name, of in (
            ("offsets", lambda lay: [r.offset for r in lay.rods]),
            ("half_lengths", lambda lay: [r.half_length for r in lay.rods]),
            ("final_ends", lambda lay: [r.final_ends for r in lay.rods]),
            ("spacing", lambda lay: lay.spacing),
        ):
            fd = (np.array(of(plus)) - np.array(of(minus))) / (2 * h)
            np.testing.assert_allclose(getattr(d, name)[..., i], fd, rtol=0, atol=1e-9)


def test_a_crossing_that_appears_within_the_stencil_is_refused():
    """Rod x1 ends 1e-5 m past rod y3's offset: a step of -1e-4 in R_x1 loses two crossings."""
    design = paper_design("hemisphere")
    genes = design.genes.copy()
    genes[0] = 2 * design.layout.spacing[1] + 1e-5
    with pytest.raises(TopologyChangeError, match="R_x1") as refused:
        layout_derivatives(Design(design.target, design.n, genes))
    assert refused.value.gene == 0 and refused.value.change == pytest.approx(-1e-4)

"""Derivatives of a design's layout with respect to its genes: each rod's offset, half length and
final end points, and the grid spacings.

These are the only layout quantities a rod network's rest geometry and prescribed ends depend on
(:mod:`gridshell.mechanics.network_derivatives`). They are closed-form trigonometry of the genes
(:func:`~gridshell.design.genes.decode` with GC1 and GC2, and
:func:`~gridshell.design.layout.boundary_point`), smooth wherever the layout is defined, and are
differentiated by the fourth-order central difference

    f'(p) = [f(p - 2h) - 8 f(p - h) + 8 f(p + h) - f(p + 2h)] / (12 h),   h = 1e-4 (m or rad):

its truncation error h^4 |f^(5)| / 30 is about 3e-18 |f^(5)| and its rounding error about
1.5 eps |f| / h = 3e-12 |f|, so for quantities of order one with derivatives of order one (radii
below 3 m, angles below pi/2) the result is exact to about 1e-11, far below any tolerance the
equilibrium sensitivities are checked to. The cost is four layouts per gene, microseconds each.

The layout's one discrete choice is which rods cross (|x_k| <= L_x and |y_j| <= L_y); where that
set is not the same at all stencil points the layout is not differentiable and
:class:`TopologyChangeError` says which gene moved which crossing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gridshell.design.design import Design
from gridshell.design.genes import decode
from gridshell.design.layout import GridLayout, build_layout

STEP = 1e-4
"""Stencil step h of the genes (m for radii, rad for angles)."""


class TopologyChangeError(ValueError):
    """The layout or network changes topology within the step a derivative needs: the rest
    geometry, hence the equilibrium, is not differentiable there. ``gene`` (its index) and
    ``change`` (the signed gene change, m or rad, at which it differs) say where, when known."""

    def __init__(self, message: str, gene: int | None = None, change: float = 0.0):
        super().__init__(message)
        self.gene, self.change = gene, change


@dataclass(frozen=True)
class LayoutDerivatives:
    """Derivatives of the layout quantities with respect to each gene (last axis, in the order
    of ``gene_names``), in m per gene unit (m or rad).

    ``offsets`` (R, G) and ``half_lengths`` (R, G) are per rod of ``layout.rods``;
    ``final_ends`` (R, 2, 2, G) their final end points; ``spacing`` (2, G) is (d_x, d_y).
    """

    layout: GridLayout
    gene_names: tuple[str, ...]
    offsets: np.ndarray
    half_lengths: np.ndarray
    final_ends: np.ndarray
    spacing: np.ndarray


def _quantities(layout: GridLayout) -> np.ndarray:
    """Offsets, half lengths, final end points and spacings of a layout, as one vector (m)."""
    rods = layout.rods
    return np.concatenate(
        [
            [r.offset for r in rods],
            [r.half_length for r in rods],
            np.ravel([r.final_ends for r in rods]),
            layout.spacing,
        ]
    )


def layout_derivatives(design: Design, step: float = STEP) -> LayoutDerivatives:
    """Derivatives of ``design``'s layout quantities with respect to its genes (see module).

    Raises
    ------
    TopologyChangeError
        When the set of crossings differs between the stencil points of some gene (within
        ``2 * step`` of that gene's value).
    """
    layout = design.layout
    names = tuple(design.gene_names)
    columns = []
    for i, name in enumerate(names):
        differences = []
        for multiple in (1, 2):  # f(p + m h) - f(p - m h): exactly zero for what i leaves alone
            pair = []
            for sign in (1, -1):
                genes = design.genes.copy()
                genes[i] += sign * multiple * step
                moved = build_layout(
                    decode(genes, design.n, design.symmetric),
                    design.target.a,
                    design.target.b,
                    design.final_angle_reading,
                )
                if not np.array_equal(moved.crossings, layout.crossings):
                    change = sign * multiple * step
                    raise TopologyChangeError(
                        f"gene {name} = {design.genes[i]:.6g}: the set of rod crossings "
                        f"changes within {change:+.1g} of it; the layout is "
                        "not differentiable there",
                        gene=i,
                        change=change,
                    )
                pair.append(_quantities(moved))
            differences.append(pair[0] - pair[1])
        columns.append((8.0 * differences[0] - differences[1]) / (12.0 * step))
    d = np.array(columns).T.reshape(-1, len(names))
    n_rods = len(layout.rods)
    return LayoutDerivatives(
        layout=layout,
        gene_names=names,
        offsets=d[:n_rods],
        half_lengths=d[n_rods : 2 * n_rods],
        final_ends=d[2 * n_rods : 6 * n_rods].reshape(n_rods, 2, 2, -1),
        spacing=d[6 * n_rods :],
    )

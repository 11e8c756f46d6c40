"""What selects the buckling branch of a static or dynamic solve: the bias force, a seeded
:class:`~gridshell.simulation.settings.Imperfection`, and the words the result records for it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from gridshell.mechanics.network import RodNetwork
from gridshell.simulation.settings import Imperfection, SimulationSettings
from gridshell.solvers.static import StaticSettings


def apply_imperfection(
    model,
    network: RodNetwork,
    settings: SimulationSettings,
    imperfection: Imperfection,
    bias: np.ndarray,
    q0: np.ndarray,
):
    """Bias force (N per DOF), start DOFs (m) and static settings with ``imperfection``
    applied: its load joins the bias, its shape offsets the free nodes of the flat start."""
    static = settings.static
    rest = network.rest_positions
    shape = imperfection.field(rest)
    if imperfection.load:
        sec = settings.section
        bias = bias.copy()
        bias[2 : 3 * network.n_nodes : 3] += (
            sec.density * sec.area * imperfection.load * network.node_lengths() * shape
        )
    if imperfection.shape:
        if settings.solver == "static":
            if settings.bias_gravity or imperfection.load:
                raise ValueError(
                    "a shape imperfection with the static solver replaces the "
                    "pre-load: it needs bias_gravity = 0 and load = 0"
                )
            static = replace(static, bias_fraction=0.0)
        q0 = q0.copy()
        free = network.free_nodes
        q0[3 * free + 2] += imperfection.shape * shape[free]
    return bias, q0, static


def branch_selection(
    settings: SimulationSettings, imperfection: Imperfection | None, static: StaticSettings
) -> str:
    """What selects the buckling branch, in words (recorded in the result)."""
    g = settings.bias_gravity
    if settings.solver == "static":
        when = f"static pre-load and lambda <= {static.bias_fraction:g}"
    else:
        when = f"t <= {settings.dynamic.bias_time:g} s"
    parts = (
        [f"{'upward' if g > 0 else 'downward'} bias gravity {abs(g):g} m/s^2 ({when})"] if g else []
    )
    if imperfection is not None and imperfection.shape and settings.solver == "static":
        parts.append(imperfection.describe() + " (static: no pre-load, no bias)")
    elif imperfection is not None and imperfection.load:
        parts.append(imperfection.describe() + f" ({when})")
    elif imperfection is not None and imperfection.shape:
        parts.append(imperfection.describe())
    if not parts:
        return "no bias, no imperfection: round-off and the solver path pick the branch"
    return " + ".join(parts)

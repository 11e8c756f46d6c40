"""Distances between two simulated shapes of the same layout at different resolutions.

Nodes of two discretisations differ, so shapes are compared along each rod at equal rest arc
length: every node of shape ``a`` is matched with the point of rod polyline ``b`` at the same
rest arc length (linear interpolation between the nodes of ``b``).
"""

from __future__ import annotations

import numpy as np

from gridshell.mechanics.network import RodNetwork
from gridshell.mechanics.symmetry import symmetry_group


def _rest_arclength(network: RodNetwork, nodes: np.ndarray) -> np.ndarray:
    seg = np.linalg.norm(np.diff(network.rest_positions[nodes], axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(seg)])


def node_distances(
    net_a: RodNetwork, pos_a: np.ndarray, net_b: RodNetwork, pos_b: np.ndarray
) -> np.ndarray:
    """Distance (m) from every rod node of shape a to shape b at equal rest arc length.

    Both networks must come from the same layout (same rods in the same order). Shared crossing
    nodes appear once per rod.
    """
    if len(net_a.rods) != len(net_b.rods):
        raise ValueError(f"shapes have {len(net_a.rods)} and {len(net_b.rods)} rods")
    out = []
    for nodes_a, nodes_b in zip(net_a.rods, net_b.rods, strict=True):
        s_a, s_b = _rest_arclength(net_a, nodes_a), _rest_arclength(net_b, nodes_b)
        s_a = s_a * (s_b[-1] / s_a[-1])  # merged stubs may shorten a rod slightly
        p_b = np.stack([np.interp(s_a, s_b, pos_b[nodes_b, k]) for k in range(3)], axis=1)
        out.append(np.linalg.norm(pos_a[nodes_a] - p_b, axis=1))
    return np.concatenate(out)


def mirror_node_distances(
    net_a: RodNetwork, pos_a: np.ndarray, net_b: RodNetwork, pos_b: np.ndarray, group=None
) -> np.ndarray:
    """:func:`node_distances` (m) from shape a to the mirror image of shape b that is nearest
    (smallest largest distance).

    The mirrors are those of ``net_b`` (:func:`gridshell.mechanics.symmetry.symmetry_group`, or
    ``group`` if given, to reuse it): a symmetric grid may buckle into any of several equivalent
    twins, and they count as the same shape.
    """
    group = symmetry_group(net_b) if group is None else group
    return min(
        (node_distances(net_a, pos_a, net_b, pos_b[perm] @ g) for g, perm in group),
        key=lambda d: float(d.max(initial=0.0)),
    )

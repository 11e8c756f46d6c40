"""Carry an equilibrium of a coarse rod network onto a finer network of the same layout.

Two resolutions of one :class:`~gridshell.design.layout.GridLayout` (``gridshell_network`` with
different ``nodes_per_cell``) have the same rods, crossings and rod ends; only the number of
edges between them differs. Each fine node is placed on its rod's coarse centreline at its rest
arc length: per rod, a cubic spline in rest arc length through the coarse nodes, with zero second
derivative at the rod ends (the pinned ends carry no moment, so the curvature vanishes there).
The spline is C2 with a jump of the third derivative at every knot, as the centreline of a rod
loaded by point forces at its crossings is. It passes through the coarse nodes, so crossings and
rod ends land exactly where the coarse solve put them, and a straight or planar coarse state (a
rod linear in arc length) is reproduced exactly.

A rod end stub merged into its crossing at the coarse resolution but not at the fine one (the
merge threshold is a fraction of an edge, see :mod:`gridshell.mechanics.network`) leaves the
coarse crossing node prescribed at the rod end's final position. For a state at full actuation
that node therefore stands for the rod end: its spline knot is moved to the rod end's rest arc
length, so the fine rod end lands on its final position and the fine crossing sits a stub length
(less than a fraction of a coarse edge) inside. A node shared by two rods gets the mean of both
rods' splines; they agree except at such a crossing.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.linalg.lapack import dgtsv

from gridshell.mechanics.network import RodNetwork


def prolongate(coarse: RodNetwork, positions: np.ndarray, fine: RodNetwork) -> np.ndarray:
    """Fine node positions (N_fine, 3), m, interpolated from the coarse ``positions``.

    ``coarse`` and ``fine`` must be two resolutions of the same layout (ValueError otherwise);
    ``positions`` (N_coarse, 3) is a state of ``coarse`` at full actuation when end stubs merge
    differently (module docstring), any state otherwise.
    """
    positions = np.asarray(positions, dtype=float)
    if positions.shape != (coarse.n_nodes, 3):
        raise ValueError(
            f"coarse positions have shape {positions.shape}, expected ({coarse.n_nodes}, 3)"
        )
    if not np.all(np.isfinite(positions)):
        raise ValueError("coarse positions must be finite")
    check_same_layout(coarse, fine)
    knots, at = [], []
    for coarse_rod, fine_rod in zip(coarse.rods, fine.rods, strict=True):
        origin, direction = _rod_axis(fine, fine_rod)
        s_fine = (fine.rest_positions[fine_rod] - origin) @ direction
        knots.append(_knots((coarse.rest_positions[coarse_rod] - origin) @ direction, s_fine))
        at.append(s_fine)
    values = natural_splines(knots, [positions[rod] for rod in coarse.rods], at)
    nodes = np.concatenate(fine.rods)
    total = np.zeros((fine.n_nodes, 3))
    np.add.at(total, nodes, values)
    count = np.bincount(nodes, minlength=fine.n_nodes)
    if np.any(count == 0):
        raise ValueError("fine network has nodes on no rod")
    return total / count[:, None]


def natural_splines(
    knots: list[np.ndarray], values: list[np.ndarray], at: list[np.ndarray]
) -> np.ndarray:
    """Natural cubic splines (zero second derivative at both ends), one per list entry, through
    ``values[k]`` (n_k, d) at the increasing ``knots[k]`` (n_k,), evaluated at ``at[k]``; the
    results stacked in order, (sum len(at[k]), d). One banded solve for all splines; an
    argument outside its knots takes the end interval's cubic."""
    return natural_splines_at(
        np.concatenate(knots),
        np.concatenate(values),
        np.array([len(k) for k in knots]),
        np.concatenate(at),
        np.repeat(np.arange(len(at)), [len(s) for s in at]),
    )


def natural_splines_at(
    knots: np.ndarray, values: np.ndarray, sizes: np.ndarray, at: np.ndarray, spline: np.ndarray
) -> np.ndarray:
    """As :func:`natural_splines`, on flat arrays: the knots (n,) and values (n, d) of all
    splines one after the other, ``sizes[k]`` of them for spline k, the arguments ``at`` (M,)
    and the spline of each, ``spline`` (M,); returns the values (M, d) in the order of ``at``."""
    t, y = np.asarray(knots, dtype=float), np.asarray(values, dtype=float)
    first = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    sub, main, sup, rhs = _spline_system(t, y, first, sizes)
    *_, second, info = dgtsv(sub, main, sup, rhs)  # second derivatives at the knots
    if info != 0:
        raise np.linalg.LinAlgError(f"spline system is singular (LAPACK gtsv info {info})")
    return _spline_values(t, y, second, first, sizes, np.asarray(at, dtype=float), spline)


@njit(cache=True)
def _spline_system(t, y, first, sizes):
    """The tridiagonal system (sub-, main, super-diagonal, right-hand sides) for the second
    derivatives M of the splines at their knots: M = 0 at the ends, and at an inner knot
    l M[i-1] + 2 (l + r) M[i] + r M[i+1] = 6 (slope to the right - slope to the left)."""
    n = t.shape[0]
    sub, main, sup = np.zeros(n - 1), np.ones(n), np.zeros(n - 1)
    rhs = np.zeros(y.shape)
    for k in range(first.shape[0]):
        for i in range(first[k] + 1, first[k] + sizes[k] - 1):
            left, right = t[i] - t[i - 1], t[i + 1] - t[i]
            sub[i - 1], main[i], sup[i] = left, 2.0 * (left + right), right
            for d in range(y.shape[1]):
                rhs[i, d] = 6.0 * ((y[i + 1, d] - y[i, d]) / right - (y[i, d] - y[i - 1, d]) / left)
    return sub, main, sup, rhs


@njit(cache=True)
def _spline_values(t, y, second, first, sizes, at, spline):
    """Values (M, d) of the splines with knots t, values y and second derivatives ``second``
    (spline k on the rows first[k]:first[k] + sizes[k]) at ``at`` (M,) on splines ``spline``:
    per argument, the interval of the last knot <= it (the first or last interval beyond the
    knots), found by bisection, and its cubic; one pass, no temporary arrays."""
    out = np.empty((at.shape[0], y.shape[1]))
    for m in range(at.shape[0]):
        s, k = at[m], spline[m]
        j, top = first[k], first[k] + sizes[k] - 2
        while j < top:
            mid = (j + top + 1) // 2
            if t[mid] <= s:
                j = mid
            else:
                top = mid - 1
        h = t[j + 1] - t[j]
        a = (t[j + 1] - s) / h
        b = 1.0 - a
        c = h * h / 6.0
        for d in range(y.shape[1]):
            out[m, d] = (
                a * y[j, d]
                + b * y[j + 1, d]
                + ((a * a * a - a) * second[j, d] + (b * b * b - b) * second[j + 1, d]) * c
            )
    return out


def check_same_layout(coarse: RodNetwork, fine: RodNetwork, tol: float = 1e-9) -> None:
    """ValueError unless the two networks are resolutions of one layout: same rods (labels and
    rest lines), same crossings (rest points, m) and the same joint representation."""
    problems = []
    if len(coarse.rods) != len(fine.rods) or coarse.rod_labels != fine.rod_labels:
        problems.append(f"rods {coarse.rod_labels} vs {fine.rod_labels}")
    elif _joint_counts(coarse) != _joint_counts(fine):
        problems.append(
            f"(crossing nodes, spring pairs) {_joint_counts(coarse)} vs {_joint_counts(fine)}"
        )
    else:
        scale = max(1.0, float(np.abs(fine.rest_positions).max()))
        gap = np.abs(
            coarse.rest_positions[coarse.crossing_nodes] - fine.rest_positions[fine.crossing_nodes]
        ).max(initial=0.0)
        if gap > tol * scale:
            problems.append(f"crossings {gap:.3g} m apart")
        for r, (a, b) in enumerate(zip(coarse.rods, fine.rods, strict=True)):
            origin, direction = _rod_axis(fine, b)
            offset = coarse.rest_positions[a] - origin
            off_line = np.abs(offset - np.outer(offset @ direction, direction)).max()
            if off_line > tol * scale:
                problems.append(f"rod {r} lies {off_line:.3g} m off its fine rest line")
                break
    if problems:
        raise ValueError("networks are not two resolutions of one layout: " + "; ".join(problems))


def edges_per_cell(network: RodNetwork) -> int | None:
    """Edges between neighbouring crossings along the rods (``nodes_per_cell`` of
    ``gridshell_network``), or None when no rod has two crossings."""
    crossing = np.zeros(network.n_nodes, dtype=bool)
    crossing[network.crossing_nodes] = True
    gaps = [np.diff(np.flatnonzero(crossing[rod])) for rod in network.rods]
    gaps = np.concatenate(gaps) if gaps else np.zeros(0, dtype=np.int64)
    return int(np.median(gaps)) if len(gaps) else None


def _joint_counts(network: RodNetwork) -> tuple[int, int]:
    return len(network.crossing_nodes), len(network.spring_pairs)


def _rod_axis(network: RodNetwork, rod: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rest position of the rod's first node and the unit vector to its last (m, -)."""
    origin = network.rest_positions[rod[0]]
    direction = network.rest_positions[rod[-1]] - origin
    return origin, direction / np.linalg.norm(direction)


def _knots(s_coarse: np.ndarray, s_fine: np.ndarray) -> np.ndarray:
    """Spline knots (m): the coarse rest arc lengths, with an end that stops short of the fine
    rod's end (a stub merged only at the coarse resolution) moved to that end."""
    knots = s_coarse.copy()
    tol = 1e-12 * max(1.0, float(np.abs(s_fine).max()))
    if knots[0] > s_fine[0] + tol:
        knots[0] = s_fine[0]
    if knots[-1] < s_fine[-1] - tol:
        knots[-1] = s_fine[-1]
    if np.any(np.diff(knots) <= 0):
        raise ValueError("coarse rod nodes are not ordered along the fine rod")
    return knots

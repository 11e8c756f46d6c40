"""Compiled damped Newton for closest points in a surface chart (used by ``ChartProjector``).

The chart's position X(ξ, η) and its jet (position, first and second derivatives) are sympy
expressions; here they are printed as scalar code and compiled with numba, and each point's
Newton iteration runs in one compiled loop. The vectorised numpy iteration it replaces spent
most of its time in the overhead of about a hundred array operations per pass, with a few
passes over the 10³-10⁴ nodes and stations of every shape fit. The iteration is the same point
by point, in the same arithmetic order: a Newton step (Gauss-Newton where the Hessian is not
positive definite), a fraction-to-the-boundary limit inside the unit disk, backtracking until
the energy drops; a point stops on a step that would leave the disk near the rim, on a step
below ``SETTLED`` (taken in full) or when no descent is left. Lengths in m, chart coordinates
dimensionless.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import sympy
from numba import njit
from sympy.printing.pycode import PythonCodePrinter

from gridshell.surfaces.formula import REMOVABLE_STEP

NEWTON_STEPS = 50
LINE_SEARCH_HALVINGS = 30
# The chart's radial derivative vanishes at the rim (a fold), so Newton converges only linearly
# on points whose closest point is the rim; within this band of sigma = 1 (radial distance
# ~ a * RIM_BAND**2 / 2 from the rim) an outward step hands them to the exact rim candidate.
RIM_BAND = 1e-3
# A Newton step (in chart units) below this is at the energy's round-off resolution: taken in
# full without a line search, and the point's last (the next would be about its square).
SETTLED = 1e-8
BOUNDARY_FRACTION = 0.1  # Newton iterates keep this share of their distance to the rim


def scalar_source(exprs, symbols) -> str:
    """Python source of ``raw(<symbols>, out)`` writing the values of ``exprs`` into ``out``
    (common subexpressions shared, ``math`` functions); ValueError for a function that has no
    scalar form."""
    printer = PythonCodePrinter({"fully_qualified_modules": True})
    subs, reduced = sympy.cse(list(exprs))
    lines = [f"    {s} = {printer.doprint(e)}" for s, e in subs]
    lines += [f"    out[{k}] = {printer.doprint(e)}" for k, e in enumerate(reduced)]
    if printer._not_supported:
        raise ValueError(f"no scalar code for {sorted(map(str, printer._not_supported))}")
    return f"def raw({', '.join(map(str, symbols))}, out):\n" + "\n".join(lines) + "\n"


def _compile(source: str):
    namespace = {"math": math}
    exec(compile(source, "<chart function>", "exec"), namespace)  # our own printed sympy code
    return njit(error_model="numpy")(namespace["raw"])


@lru_cache(maxsize=16)
def chart_newton(position_source: str, jet_source: str):
    """Compiled ``newton(p, xi, eta)`` for the chart printed as ``position_source`` (3 values)
    and ``jet_source`` (18: position, d/dξ, d/dη, d²/dξ², d²/dξdη, d²/dη², 3 each), both
    :func:`scalar_source` of (ξ, η): refines the chart seeds ``xi``, ``eta`` (n,) of the points
    ``p`` (n, 3) in place. Kept per chart: numba compiles it on its first call."""
    position_raw, jet_raw = _compile(position_source), _compile(jet_source)

    @njit(error_model="numpy")
    def energy(p, xi, eta, out):
        _evaluate(position_raw, xi, eta, out)
        r0, r1, r2 = out[0] - p[0], out[1] - p[1], out[2] - p[2]
        return r0 * r0 + r1 * r1 + r2 * r2

    @njit(error_model="numpy")
    def newton(p, xi, eta):
        jet, position = np.empty(18), np.empty(3)
        for i in range(len(xi)):
            w1, w2 = xi[i], eta[i]
            e = energy(p[i], w1, w2, position)
            for _ in range(NEWTON_STEPS):
                _evaluate(jet_raw, w1, w2, jet)
                d1, d2 = _newton_step(p[i], jet)
                size = math.hypot(d1, d2)
                outward = (w1 * w1 + w2 * w2 >= 1.0 - RIM_BAND) and (w1 * d1 + w2 * d2 > 0)
                if not size > 1e-14 or outward:
                    break
                alpha = _step_limit(w1, w2, d1, d2)
                if size < SETTLED:  # the last step, taken without a line search
                    w1, w2 = w1 + alpha * d1, w2 + alpha * d2
                    break
                en = e
                for _ in range(LINE_SEARCH_HALVINGS):
                    xn, yn = w1 + alpha * d1, w2 + alpha * d2
                    en = energy(p[i], xn, yn, position)
                    if en < e:
                        break
                    alpha = 0.5 * alpha
                if not en < e:
                    break  # no descent left
                w1, w2, e = xn, yn, en
            xi[i], eta[i] = w1, w2

    return newton


@njit(error_model="numpy")
def _evaluate(raw, xi, eta, out):
    """``raw(xi, eta, out)``; a NaN (an isolated 0/0 where the expression has a limit) is
    replaced by the mean of the values at ``REMOVABLE_STEP`` on both sides along ξ and η when
    those are all finite, as :func:`gridshell.surfaces.formula.lambdify_stack` does."""
    raw(xi, eta, out)
    for value in out:
        if math.isnan(value):
            break
    else:
        return
    around = np.empty((4, len(out)))
    step_xi = REMOVABLE_STEP * max(1.0, abs(xi))
    step_eta = REMOVABLE_STEP * max(1.0, abs(eta))
    raw(xi + step_xi, eta, around[0])
    raw(xi - step_xi, eta, around[1])
    raw(xi, eta + step_eta, around[2])
    raw(xi, eta - step_eta, around[3])
    for k in range(len(out)):
        if np.isnan(out[k]) and np.isfinite(around[:, k]).all():
            out[k] = (((around[0, k] + around[1, k]) + around[2, k]) + around[3, k]) / 4.0


@njit(error_model="numpy", cache=True)
def _newton_step(p, jet):
    """Newton (or Gauss-Newton) step (dξ, dη) for ½|X(ξ, η) − p|² from the jet at (ξ, η)."""
    r0, r1, r2 = jet[0] - p[0], jet[1] - p[1], jet[2] - p[2]
    g1 = r0 * jet[3] + r1 * jet[4] + r2 * jet[5]
    g2 = r0 * jet[6] + r1 * jet[7] + r2 * jet[8]
    j11 = jet[3] * jet[3] + jet[4] * jet[4] + jet[5] * jet[5]
    j12 = jet[3] * jet[6] + jet[4] * jet[7] + jet[5] * jet[8]
    j22 = jet[6] * jet[6] + jet[7] * jet[7] + jet[8] * jet[8]
    h11 = j11 + (r0 * jet[9] + r1 * jet[10] + r2 * jet[11])
    h12 = j12 + (r0 * jet[12] + r1 * jet[13] + r2 * jet[14])
    h22 = j22 + (r0 * jet[15] + r1 * jet[16] + r2 * jet[17])
    if not ((h11 > 0) and (h11 * h22 - h12 * h12 > 1e-12 * h11 * h22)):
        h11, h12, h22 = j11, j12, j22
    det = h11 * h22 - h12 * h12
    return -(h22 * g1 - h12 * g2) / det, -(h11 * g2 - h12 * g1) / det


@njit(error_model="numpy", cache=True)
def _step_limit(xi, eta, dxi, deta):
    """Largest α <= 1 keeping 1 − |w + α d|² >= τ (1 − |w|²), w = (ξ, η).

    A fraction-to-the-boundary rule (τ = BOUNDARY_FRACTION): iterates approach the rim of the
    unit disk at most tenfold per step.
    """
    shrink = (1.0 - BOUNDARY_FRACTION) * max(1.0 - xi * xi - eta * eta, 0.0)
    A = dxi * dxi + deta * deta
    B = 2.0 * (xi * dxi + eta * deta)
    root = 2.0 * shrink / (B + math.sqrt(B * B + 4.0 * A * shrink))
    return min(root, 1.0) if np.isfinite(root) else 1.0

"""Stresses and utilisation of the rods of an equilibrium (linear elastic, SI units).

At each interior node (a bending stencil) the models give the material curvatures kappa1,
kappa2 (1/m: the integrated DER curvatures over the rest Voronoi length, so M = EI kappa) and
the twist rate (rad/m). From them, for the section's extreme fibres (c1, c2 along m1, m2):

- axial stress sigma_a = E eps per edge;
- bending stress at the extreme fibre, exact for a linear stress field over the section:
  round sections (circle, tube) E |kappa| r with the resultant |kappa|; a rectangle
  |M1| / W1 + |M2| / W2 = E (|kappa1| c1 + |kappa2| c2) (a corner); an ellipse
  E sqrt((kappa1 c1)² + (kappa2 c2)²);
- torsional shear tau = GJ twist / W_t (:attr:`Section.torsion_modulus`; zero in the
  centreline model, whose equilibrium twist is zero).

An edge takes the larger of the values at its two end nodes (a rod's end nodes carry no
moment). Utilisation (design strengths of the section), after EN 1995-1-1 section 6:

    u = max(|sigma_a| / f_a + sigma_b / f_m,  tau / f_v)

the linear interaction of axial force and bending (eq. 6.17; for compression eq. 6.19 squares
the axial term, which the linear form bounds from above) and the torsion check
tau <= k_shape f_v (eq. 6.14) with k_shape = 1 (conservative). Without a shear strength the
shear check is skipped; without a bending strength no utilisation is computed.

A lower bound before any simulation (:func:`least_utilisation`): a rod lying on a surface bends
at least by the surface's normal curvature in its direction, whose magnitude is at least
min(|k1|, |k2|) where the surface is elliptic (K > 0). The least such value over the target
bends every rod of a shape that fits it, so the fibre stress is at least E c_min k_min.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from gridshell.mechanics.energies.frames import HAIRPIN_FLOOR
from gridshell.mechanics.network import RodNetwork
from gridshell.mechanics.section import Section
from gridshell.surfaces.targets import Target


@njit(cache=True)
def curvature_binormals(x: np.ndarray, stencils: np.ndarray) -> np.ndarray:
    """kappa_b = 2 (e0 x e1) / (|e0||e1| + e0.e1) of every stencil (s, 3), dimensionless; the
    denominator is kept at least ``HAIRPIN_FLOOR`` |e0||e1| (a folded stencil stays finite).
    One compiled pass, in the arithmetic order of the numpy expression it replaces."""
    out = np.empty((stencils.shape[0], 3))
    for k in range(stencils.shape[0]):
        a, b, c = stencils[k, 0], stencils[k, 1], stencils[k, 2]
        u0, u1, u2 = x[b, 0] - x[a, 0], x[b, 1] - x[a, 1], x[b, 2] - x[a, 2]
        v0, v1, v2 = x[c, 0] - x[b, 0], x[c, 1] - x[b, 1], x[c, 2] - x[b, 2]
        l0l1 = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2) * math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        bent = l0l1 + ((u0 * v0 + u2 * v2) + u1 * v1)  # the order of numpy's einsum
        floor = HAIRPIN_FLOOR * l0l1
        denominator = bent if (bent >= floor or bent != bent) else floor  # as np.maximum
        out[k, 0] = 2.0 * (u1 * v2 - u2 * v1) / denominator
        out[k, 1] = 2.0 * (u2 * v0 - u0 * v2) / denominator
        out[k, 2] = 2.0 * (u0 * v1 - u1 * v0) / denominator
    return out


@dataclass(frozen=True)
class RodStresses:
    """Stresses (Pa) per edge, curvature (1/m), and the utilisation (1) where the section has
    design strengths (else None); per rod the largest utilisation, the global index of the
    edge where it occurs, and the smallest bending radius (m, inf for a straight rod)."""

    axial: np.ndarray
    bending: np.ndarray
    shear: np.ndarray
    curvature: np.ndarray
    utilisation: np.ndarray | None
    rod_max_utilisation: np.ndarray | None
    rod_max_utilisation_edge: np.ndarray | None
    rod_min_bending_radius: np.ndarray

    @property
    def max_utilisation(self) -> float | None:
        return None if self.utilisation is None else float(self.utilisation.max(initial=0.0))

    def worst(self) -> str:
        """Where the largest utilisation occurs and what makes it up, in words."""
        if self.utilisation is None:
            return "no design strength"
        k = int(np.argmax(self.utilisation))
        return (
            f"utilisation {self.utilisation[k]:.3g} at edge {k}: axial "
            f"{self.axial[k] / 1e6:.3g} MPa, bending {self.bending[k] / 1e6:.3g} MPa, "
            f"shear {self.shear[k] / 1e6:.3g} MPa"
        )


def _bending_stress(section: Section, kappa: np.ndarray) -> np.ndarray:
    """Extreme-fibre bending stress (Pa) of material curvatures kappa (s, 2) in 1/m."""
    e = section.youngs_modulus
    c1, c2 = section.fibre_distances
    if section.isotropic:
        return e * c1 * np.hypot(kappa[:, 0], kappa[:, 1])
    if section.shape == "rectangle":
        return e * (np.abs(kappa[:, 0]) * c1 + np.abs(kappa[:, 1]) * c2)
    return e * np.hypot(kappa[:, 0] * c1, kappa[:, 1] * c2)


def _per_edge(network: RodNetwork, values: np.ndarray) -> np.ndarray:
    """Per-edge maximum of per-stencil values over the edge's end nodes."""
    out = np.zeros(network.n_edges)
    for side in (0, 1):
        np.maximum.at(out, network.stencil_edges[:, side], values)
    return out


def utilisation(
    section: Section, axial: np.ndarray, bending: np.ndarray, shear: np.ndarray
) -> np.ndarray | None:
    """Utilisation (1) of the module docstring's rule; None without design strengths."""
    if not section.has_strength:
        return None
    f_a = section.axial_strength or section.bending_strength
    normal = np.abs(axial) / f_a + bending / section.bending_strength
    if section.shear_strength is None:
        return normal
    return np.maximum(normal, shear / section.shear_strength)


def rod_stresses(
    network: RodNetwork,
    section: Section,
    strain: np.ndarray,
    kappa: np.ndarray,
    twist_rate: np.ndarray,
) -> RodStresses:
    """Stresses and utilisation of every edge and rod.

    strain: (m,) axial strain per edge; kappa: (s, 2) material curvatures (1/m) and
    twist_rate: (s,) rad/m per stencil (``model.curvatures(q)``)."""
    axial = section.youngs_modulus * np.asarray(strain, dtype=float)
    bending = _per_edge(network, _bending_stress(section, kappa))
    shear = _per_edge(network, section.GJ * np.abs(twist_rate) / section.torsion_modulus)
    curvature = _per_edge(network, np.hypot(kappa[:, 0], kappa[:, 1]))
    u = utilisation(section, axial, bending, shear)
    n_rods = len(network.rods)
    with np.errstate(divide="ignore"):
        min_radius = 1.0 / _rod_max(network.edge_rod, n_rods, curvature)
    if u is None:
        rod_u = rod_edge = None
    else:
        rod_edge = _rod_argmax(network.edge_rod, n_rods, u)
        rod_u = u[rod_edge]
    return RodStresses(axial, bending, shear, curvature, u, rod_u, rod_edge, min_radius)


@njit(cache=True)
def _rod_max(edge_rod, n_rods, values):
    """Per rod, the largest of ``values`` (per edge) over its edges and 0 (NaN if any is),
    as ``values[edges].max(initial=0.0)``."""
    out = np.zeros(n_rods)
    for e in range(edge_rod.shape[0]):
        r, v = edge_rod[e], values[e]
        if not out[r] >= v and out[r] == out[r]:  # np.maximum: a NaN wins
            out[r] = v
    return out


@njit(cache=True)
def _rod_argmax(edge_rod, n_rods, values):
    """Per rod, the edge of its largest ``values`` (the first of equal ones, the first NaN if
    any), as ``edges[np.argmax(values[edges])]`` with the rod's edges in increasing order."""
    out = np.full(n_rods, -1, np.int64)
    for e in range(edge_rod.shape[0]):
        r, v = edge_rod[e], values[e]
        best = out[r]
        if best < 0 or (values[best] == values[best] and (v > values[best] or v != v)):
            out[r] = e
    return out


def least_curvature(target: Target, samples: int = 24, rim: float = 0.95) -> float:
    """Least min(|k1|, |k2|) (1/m) over the target's elliptic points (0 where it is saddle
    shaped or flat somewhere), on a polar grid out to ``rim`` of the boundary; principal
    curvatures of the graph z = f(x, y), second derivatives by central differences of the
    symbolic slopes."""
    r, t = np.meshgrid(np.linspace(0, rim, samples), np.linspace(0, 2 * np.pi, 2 * samples))
    x, y = (target.a * r * np.cos(t)).ravel(), (target.b * r * np.sin(t)).ravel()
    step = 1e-6 * max(target.a, target.b)
    p, q = target.height_gradient(x, y)
    xp, yp = target.height_gradient(x + step, y)
    xm, ym = target.height_gradient(x - step, y)
    xq, yq = target.height_gradient(x, y + step)
    xn, yn = target.height_gradient(x, y - step)
    fxx, fxy, fyy = (xp - xm) / (2 * step), (yp - ym + xq - xn) / (4 * step), (yq - yn) / (2 * step)
    w = np.sqrt(1 + p**2 + q**2)
    first = (1 + p**2) * (1 + q**2) - (p * q) ** 2
    gauss = (fxx * fyy - fxy**2) / (w**2 * first)
    mean = ((1 + q**2) * fxx - 2 * p * q * fxy + (1 + p**2) * fyy) / (2 * w * first)
    if not np.all(np.isfinite(gauss)) or gauss.min() <= 0:
        return 0.0
    return float(np.min(np.abs(mean) - np.sqrt(np.maximum(mean**2 - gauss, 0.0))))


def least_utilisation(section: Section, target: Target) -> float:
    """Lower bound of the largest utilisation of any design that fits ``target`` (module
    docstring): E c_min k_min / f_m (0 without a bending strength)."""
    if not section.has_strength:
        return 0.0
    stress = section.youngs_modulus * min(section.fibre_distances) * least_curvature(target)
    return stress / section.bending_strength

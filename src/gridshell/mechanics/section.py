"""Rod material and cross-section: stiffnesses, section moduli and strengths (SI units).

Defaults follow the paper (section 5.1): E = 1 GPa, Poisson ratio 0.5, circular rods of radius
1 cm. The paper gives no density; 1000 kg/m³ is our default and only matters for the dynamic
solver. Shapes:

- ``"circle"``: radius ``radius``; with ``radius_2`` an ellipse (see below).
- ``"tube"``: outer radius ``radius``, wall ``wall_thickness``.
- ``"rectangle"``: ``width`` b in the shell surface by ``height`` h normal to it.

Orientation. The material frame (m1, m2, t) of the full model starts with m1 normal to the flat
grid (:mod:`gridshell.mechanics.full`), and kappa1 = kb . m2 is the curvature that bends the
rod towards m1, out of the shell surface, with stiffness ``EI[0]`` = E int(y1² dA), y1 the
section coordinate along m1. So the section extent along m1 is ``height`` (a rectangle) or
``radius_2`` (an ellipse), the one along m2 ``width`` or ``radius``: a lath with h < b bends
about its weak axis when the grid buckles out of plane. A non-round section needs the full
model (twist and a material frame), a round one (circle, tube) allows the centreline model.

``shear_modulus`` (Pa, optional) replaces E / (2 (1 + nu)) for orthotropic materials such as
timber. Strengths (Pa, optional): ``bending_strength`` f_m, ``axial_strength`` f_a (default f_m) and
``shear_strength`` f_v are design values for :mod:`gridshell.mechanics.stresses`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Literal, get_args

import numpy as np

SectionShape = Literal["circle", "tube", "rectangle"]
SHAPES: tuple[str, ...] = get_args(SectionShape)
PAPER_RADIUS = 0.01
"""Rod radius of the paper (section 5.1), m."""

_SHAPE_FIELDS = {
    "circle": ("radius",),
    "tube": ("radius", "wall_thickness"),
    "rectangle": ("width", "height"),
}
_OPTIONAL_FIELDS = {"circle": ("radius_2",), "tube": (), "rectangle": ()}
_DIMENSIONS = ("radius", "radius_2", "wall_thickness", "width", "height")
_STRENGTHS = ("bending_strength", "axial_strength", "shear_strength")


def _positive(name: str, value) -> None:
    if isinstance(value, bool) or not (
        isinstance(value, (int, float)) and np.isfinite(value) and value > 0
    ):
        raise ValueError(f"section {name} must be a positive number, got {value!r}")


@dataclass(frozen=True)
class Section:
    """Material and cross-section of every rod (see the module docstring for shapes and axes).

    Lengths in m, ``youngs_modulus`` and strengths in Pa, ``density`` in kg/m³. ``radius``
    defaults to the paper's 1 cm for round shapes and must be unset for a rectangle.
    """

    youngs_modulus: float = 1.0e9
    poisson_ratio: float = 0.5
    radius: float | None = None
    radius_2: float | None = None
    density: float = 1000.0
    shape: SectionShape = "circle"
    wall_thickness: float | None = None
    width: float | None = None
    height: float | None = None
    bending_strength: float | None = None
    axial_strength: float | None = None
    shear_strength: float | None = None
    shear_modulus: float | None = None

    def __post_init__(self):
        if self.shape not in SHAPES:
            raise ValueError(
                f"section shape: unknown shape {self.shape!r}; expected one of {SHAPES}"
            )
        if self.shape != "rectangle" and self.radius is None:
            object.__setattr__(self, "radius", PAPER_RADIUS)
        needed, optional = _SHAPE_FIELDS[self.shape], _OPTIONAL_FIELDS[self.shape]
        for name in _DIMENSIONS:
            value = getattr(self, name)
            if name in needed and value is None:
                raise ValueError(f"section {name}: a {self.shape} needs it (m)")
            if value is None:
                continue
            if name not in needed + optional:
                raise ValueError(
                    f"section {name}: not a dimension of a {self.shape} "
                    f"(it takes {', '.join(needed + optional)})"
                )
            _positive(name, value)
        if self.shape == "tube" and not self.wall_thickness < self.radius:
            raise ValueError(
                f"section wall_thickness ({self.wall_thickness!r} m) must be below the outer "
                f"radius ({self.radius!r} m)"
            )
        for name in ("youngs_modulus", "density"):
            _positive(name, getattr(self, name))
        if self.shear_modulus is not None:
            _positive("shear_modulus", self.shear_modulus)
        for name in _STRENGTHS:
            if getattr(self, name) is not None:
                _positive(name, getattr(self, name))
        if (
            self.axial_strength is not None or self.shear_strength is not None
        ) and self.bending_strength is None:
            raise ValueError("section bending_strength: needed with axial or shear strength")
        if not -1.0 < self.poisson_ratio <= 0.5:
            raise ValueError(
                f"section poisson_ratio must lie in (-1, 0.5], got {self.poisson_ratio!r}"
            )

    @property
    def semi_axes(self) -> tuple[float, float]:
        """Ellipse semi-axes (m): ``radius`` along m2, ``radius_2`` along m1 (circle or tube:
        the outer radius twice)."""
        if self.shape == "rectangle":
            raise ValueError("a rectangle has no semi-axes; see width and height")
        return self.radius, self.radius if self.radius_2 is None else self.radius_2

    @property
    def isotropic(self) -> bool:
        """A round section (circle with equal radii, or tube): bending and stress are the same
        in every direction, so the centreline model applies."""
        return self.shape == "tube" or (
            self.shape == "circle" and self.radius_2 in (None, self.radius)
        )

    @property
    def inner_radius(self) -> float:
        """Inner radius of a tube (m); 0 for a solid circle."""
        return self.radius - self.wall_thickness if self.shape == "tube" else 0.0

    @property
    def area(self) -> float:
        if self.shape == "rectangle":
            return self.width * self.height
        if self.shape == "tube":
            return np.pi * (self.radius**2 - self.inner_radius**2)
        r1, r2 = self.semi_axes
        return np.pi * r1 * r2

    @property
    def G(self) -> float:
        """Shear modulus (Pa): ``shear_modulus`` if given (timber: far below the isotropic
        value), else E / (2 (1 + nu))."""
        if self.shear_modulus is not None:
            return self.shear_modulus
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))

    @property
    def EA(self) -> float:
        """Axial stiffness (N)."""
        return self.youngs_modulus * self.area

    @property
    def second_moments(self) -> tuple[float, float]:
        """(I1, I2) in m^4: int(y1² dA) resisting kappa1 (bending towards m1, out of the shell
        surface) and int(y2² dA) resisting kappa2 (towards m2, in the surface)."""
        if self.shape == "rectangle":
            b, h = self.width, self.height
            return b * h**3 / 12.0, h * b**3 / 12.0
        if self.shape == "tube":
            i = np.pi * (self.radius**4 - self.inner_radius**4) / 4.0
            return i, i
        r1, r2 = self.semi_axes
        return np.pi * r1 * r2**3 / 4.0, np.pi * r1**3 * r2 / 4.0

    @property
    def EI(self) -> tuple[float, float]:
        """Bending stiffnesses (N m²) for kappa1 (out of the shell surface) and kappa2."""
        if self.shape == "circle":  # the expression of the paper's rod, kept to the last bit
            r1, r2 = self.semi_axes
            return (
                self.youngs_modulus * np.pi * r1 * r2**3 / 4.0,
                self.youngs_modulus * np.pi * r1**3 * r2 / 4.0,
            )
        i1, i2 = self.second_moments
        return self.youngs_modulus * i1, self.youngs_modulus * i2

    @property
    def fibre_distances(self) -> tuple[float, float]:
        """Extreme fibre distances (c1, c2) in m along m1 and m2 (stress = E kappa c)."""
        if self.shape == "rectangle":
            return self.height / 2.0, self.width / 2.0
        r1, r2 = self.semi_axes
        return r2, r1

    @property
    def torsion_constant(self) -> float:
        """Saint-Venant torsion constant J (m^4): circle and tube polar moment, ellipse
        pi a³ b³ / (a² + b²), rectangle by the series of Timoshenko & Goodier (Theory of
        Elasticity, 3rd ed., section 109)."""
        if self.shape == "rectangle":
            return rectangle_torsion(self.width, self.height)[0]
        if self.shape == "tube":
            return np.pi * (self.radius**4 - self.inner_radius**4) / 2.0
        r1, r2 = self.semi_axes
        return np.pi * r1**3 * r2**3 / (r1**2 + r2**2)

    @property
    def torsion_modulus(self) -> float:
        """W_t (m³) with largest shear stress tau = T / W_t under a torque T: circle and tube
        J / r_outer, ellipse pi a b² / 2 (b the smaller semi-axis), rectangle from the series."""
        if self.shape == "rectangle":
            return rectangle_torsion(self.width, self.height)[1]
        if self.shape == "tube":
            return self.torsion_constant / self.radius
        a, b = sorted(self.semi_axes, reverse=True)
        return np.pi * a * b**2 / 2.0

    @property
    def GJ(self) -> float:
        """Torsional stiffness (N m²)."""
        if self.shape == "circle":
            r1, r2 = self.semi_axes
            return self.G * np.pi * r1**3 * r2**3 / (r1**2 + r2**2)
        return self.G * self.torsion_constant

    @property
    def twist_inertia(self) -> float:
        """Polar mass moment of inertia per unit length (kg m), rho (I1 + I2)."""
        if self.shape == "circle":
            r1, r2 = self.semi_axes
            return self.density * np.pi * r1 * r2 * (r1**2 + r2**2) / 4.0
        return self.density * sum(self.second_moments)

    @property
    def has_strength(self) -> bool:
        """Design strengths given: utilisation can be computed."""
        return self.bending_strength is not None

    def describe(self) -> str:
        """Shape, dimensions and material in words (mm, GPa, MPa)."""
        if self.shape == "rectangle":
            shape = f"rectangle {1e3 * self.width:g} x {1e3 * self.height:g} mm (b x h)"
        elif self.shape == "tube":
            shape = f"tube d = {2e3 * self.radius:g} mm, wall {1e3 * self.wall_thickness:g} mm"
        elif self.isotropic:
            shape = f"circle d = {2e3 * self.radius:g} mm"
        else:
            shape = f"ellipse semi-axes {1e3 * self.radius:g} x {1e3 * self.radius_2:g} mm"
        text = f"{shape}, E = {self.youngs_modulus / 1e9:g} GPa"
        if self.has_strength:
            text += f", f_m = {self.bending_strength / 1e6:g} MPa"
        return text

    def as_dict(self) -> dict:
        return asdict(self)


def rectangle_torsion(width: float, height: float, terms: int = 50) -> tuple[float, float]:
    """(J, W_t) of a solid b x h rectangle (m^4, m³) by the Saint-Venant series (Timoshenko &
    Goodier, section 109), with a the long and c the short side:

        J = a c³ / 3 [1 - 192 c / (pi^5 a) sum_n tanh(n pi a / 2c) / n^5]
        tau_max = T c k / J,   k = 1 - 8 / pi² sum_n 1 / (n² cosh(n pi a / 2c)),  n = 1, 3, ...

    so W_t = J / (c k); b/h = 1: J = 0.1406 c^4, tau = T / (0.208 c³)."""
    a, c = max(width, height), min(width, height)
    n = np.arange(1, 2 * terms, 2, dtype=float)
    x = n * np.pi * a / (2.0 * c)
    j = a * c**3 / 3.0 * (1.0 - 192.0 * c / (np.pi**5 * a) * np.sum(np.tanh(x) / n**5))
    k = 1.0 - 8.0 / np.pi**2 * np.sum(1.0 / (n**2 * np.cosh(np.minimum(x, 700.0))))
    return j, j / (c * k)

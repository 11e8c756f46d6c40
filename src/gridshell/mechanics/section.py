"""Rod material and cross-section: stiffnesses and inertia (SI units).

Defaults follow the paper (section 5.1): E = 1 GPa, Poisson ratio 0.5, circular rods of radius
1 cm. The paper gives no density; 1000 kg/m³ is our default and only matters for the dynamic
solver. An elliptic section (``radius_2`` different from ``radius``) makes bending anisotropic
and needs the full model with twist; a circular one allows the centreline model.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class Section:
    """Material and cross-section of every rod.

    ``radius`` is the semi-axis along the material direction m1 and ``radius_2`` (default: equal,
    a circle) along m2, in m; ``youngs_modulus`` in Pa; ``density`` in kg/m³.
    """

    youngs_modulus: float = 1.0e9
    poisson_ratio: float = 0.5
    radius: float = 0.01
    radius_2: float | None = None
    density: float = 1000.0

    def __post_init__(self):
        for name in ("youngs_modulus", "radius", "density"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"section {name} must be a positive number, got {value!r}")
        if self.radius_2 is not None and not (np.isfinite(self.radius_2) and self.radius_2 > 0):
            raise ValueError(f"section radius_2 must be a positive number, got {self.radius_2!r}")
        if not -1.0 < self.poisson_ratio <= 0.5:
            raise ValueError(
                f"section poisson_ratio must lie in (-1, 0.5], got {self.poisson_ratio!r}"
            )

    @property
    def semi_axes(self) -> tuple[float, float]:
        return self.radius, self.radius if self.radius_2 is None else self.radius_2

    @property
    def isotropic(self) -> bool:
        """Equal bending stiffness in every direction (circular section)."""
        r1, r2 = self.semi_axes
        return r1 == r2

    @property
    def area(self) -> float:
        r1, r2 = self.semi_axes
        return np.pi * r1 * r2

    @property
    def shear_modulus(self) -> float:
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))

    @property
    def EA(self) -> float:
        """Axial stiffness (N)."""
        return self.youngs_modulus * self.area

    @property
    def EI(self) -> tuple[float, float]:
        """Bending stiffnesses (N m²) for curvature about m1 (kappa1) and about m2 (kappa2)."""
        r1, r2 = self.semi_axes
        return (
            self.youngs_modulus * np.pi * r1 * r2**3 / 4.0,
            self.youngs_modulus * np.pi * r1**3 * r2 / 4.0,
        )

    @property
    def GJ(self) -> float:
        """Torsional stiffness (N m²); for an ellipse J = pi r1³ r2³ / (r1² + r2²)."""
        r1, r2 = self.semi_axes
        return self.shear_modulus * np.pi * r1**3 * r2**3 / (r1**2 + r2**2)

    @property
    def twist_inertia(self) -> float:
        """Polar mass moment of inertia per unit length (kg m), rho (I1 + I2)."""
        r1, r2 = self.semi_axes
        return self.density * np.pi * r1 * r2 * (r1**2 + r2**2) / 4.0

    def as_dict(self) -> dict:
        return asdict(self)

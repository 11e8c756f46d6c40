"""Named rods (material and section) with the sources of their values, and a rod from a preset
plus overrides (the config's ``rod`` mapping and the CLI's ``--rod``).

Design strengths of timber follow EN 1995-1-1: f_d = k_mod f_k / gamma_M with k_mod = 0.9
(short-term action: the bending of the grid during erection; service class 1 or 2, solid
timber, Table 3.1) and gamma_M = 1.3 (solid timber, Table 2.3). Every length is in m, every
stress and modulus in Pa.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass

from gridshell.mechanics.section import Section

TIMBER_K_MOD = 0.9
TIMBER_GAMMA_M = 1.3


def _timber(characteristic: float) -> float:
    """EN 1995-1-1 design value of a characteristic timber strength (Pa)."""
    return TIMBER_K_MOD * characteristic / TIMBER_GAMMA_M


@dataclass(frozen=True)
class RodPreset:
    """A named rod: its section and material, what it is, and where the values come from."""

    section: Section
    description: str
    sources: str


PRESETS: dict[str, RodPreset] = {
    "paper-rod": RodPreset(
        Section(bending_strength=0.01 * Section().youngs_modulus),
        "the paper's rod: circle d = 20 mm, E = 1 GPa, nu = 0.5",
        "E, nu and r: the paper, section 5.1. The paper gives no density (1000 kg/m³ is ours, "
        "used by the dynamic solver only) and no strength: f = 0.01 E = 10 MPa is the study's "
        "1 % strain limit read as a fibre stress, so utilisation 1 is a fibre strain of 1 %.",
    ),
    "gfrp-tube": RodPreset(
        Section(
            shape="tube",
            radius=0.003,
            wall_thickness=0.001,
            youngs_modulus=25.5e9,
            poisson_ratio=0.3,
            density=1850.0,
            bending_strength=400e6,
        ),
        "pultruded E-glass/polyester tube d = 6 mm, wall 1 mm (a model-scale tube: the "
        "41.7 x 3.5 mm tubes of built GFRP gridshells bend to radii of metres)",
        "E = 25.5 GPa and strength 400 MPa (a characteristic rupture stress, no partial "
        "factor): Douthe, Baverel & Caron, Gridshell structures in glass fibre reinforced "
        "polymers, Construction and Building Materials 24 (2010) 1580-1589; density typical "
        "of pultruded GFRP.",
    ),
    "timber-lath": RodPreset(
        Section(
            shape="rectangle",
            width=0.6e-3,
            height=0.5e-3,
            youngs_modulus=14.0e9,
            shear_modulus=0.88e9,
            density=500.0,
            bending_strength=_timber(40e6),
            axial_strength=_timber(26e6),
            shear_strength=_timber(4.0e6),
        ),
        "softwood lath of strength class C40, b x h = 0.6 x 0.5 mm, bent about its weak axis: "
        "sized for the 1 m targets, whose rods bend to curvatures of 4-6 /m (the Gaussian's "
        "apex: 5.6 /m); the design fibre strain f_m,d / E = 0.2 % then allows h up to about "
        "0.7 mm. Wider laths (b = 2 h) carry the rods' in-plane curvature on their strong axis "
        "and end on unstable (laterally buckled) equilibria in many designs. A 50 x 35 mm lath "
        "would need radii above 9 m.",
        "EN 338:2016, C40: E0,mean = 14.0 GPa, G_mean = 0.88 GPa, rho_mean = 500 kg/m³, "
        "f_m,k = 40 MPa, f_t,0,k = 26 MPa, f_v,k = 4.0 MPa; design values by EN 1995-1-1 "
        "with k_mod = 0.9, gamma_M = 1.3 (module docstring).",
    ),
}

_FIELDS = tuple(f.name for f in dataclasses.fields(Section))
_SHAPE_DIMENSIONS = ("radius", "radius_2", "wall_thickness", "width", "height")


def rod_section(spec: Mapping | None = None) -> Section:
    """The rod of ``spec``: ``{"preset": name}`` and/or any :class:`Section` field overriding
    it (no preset: the fields alone, over the paper's defaults). A ``shape`` other than the
    preset's keeps its material and drops its dimensions. ValueError naming the bad key."""
    spec = dict(spec or {})
    name = spec.pop("preset", None)
    unknown = sorted(set(spec) - set(_FIELDS))
    if unknown:
        raise ValueError(f"rod.{unknown[0]}: unknown key (valid: preset, {', '.join(_FIELDS)})")
    base = {}
    if name is not None:
        if name not in PRESETS:
            raise ValueError(f"rod.preset: unknown preset {name!r} (valid: {', '.join(PRESETS)})")
        base = dataclasses.asdict(PRESETS[name].section)
        if spec.get("shape", base["shape"]) != base["shape"]:
            base = {k: v for k, v in base.items() if k not in _SHAPE_DIMENSIONS}
    if spec.get("shape", base.get("shape", "circle")) == "rectangle":
        base.pop("radius", None)
    try:
        return Section(**(base | spec))
    except ValueError as exc:
        raise ValueError(f"rod: {exc}") from None

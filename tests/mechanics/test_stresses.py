"""Section properties, material-frame orientation and rod stresses against closed forms."""

import numpy as np
import pytest

from gridshell.mechanics.centreline import CentrelineModel
from gridshell.mechanics.full import FullModel
from gridshell.mechanics.network import single_rod_network
from gridshell.mechanics.presets import PRESETS
from gridshell.mechanics.section import Section, rectangle_torsion
from gridshell.mechanics.stresses import least_curvature, least_utilisation, rod_stresses
from gridshell.surfaces import paper_target

N_EDGES = 200
RADIUS = 0.5  # m, the circle the rod is bent to
RECTANGLE = Section(
    shape="rectangle",
    width=0.004,
    height=0.002,
    youngs_modulus=11e9,
    shear_modulus=0.69e9,
    bending_strength=16e6,
    axial_strength=10e6,
    shear_strength=2.5e6,
)
TUBE = Section(shape="tube", radius=0.005, wall_thickness=0.001, bending_strength=1e8)


def _rod():
    return single_rod_network([0, 0, 0], [1, 0, 0], N_EDGES)


def _arc(network, plane: str) -> np.ndarray:
    """Node positions, in rod order, on a circle of RADIUS with chords equal to the rest edge
    lengths, bent towards +z (out of the flat grid) or +y (in its plane)."""
    chord = network.rest_lengths[0]
    angle = 2 * np.arcsin(chord / (2 * RADIUS)) * np.arange(network.n_nodes)
    along, across = RADIUS * np.sin(angle), RADIUS * (1 - np.cos(angle))
    x = np.zeros((network.n_nodes, 3))
    x[:, 0] = along
    x[:, 2 if plane == "out" else 1] = across
    return x


def _state(model, x, theta=None):
    q = np.zeros(model.n_dofs)
    q[: model.n_position_dofs] = x.ravel()
    if theta is not None:
        q[model.n_position_dofs :] = theta
    return q


def _bent(model, plane):
    network = model.network
    x = np.zeros((network.n_nodes, 3))
    x[network.rods[0]] = _arc(network, plane)  # nodes are renumbered for bandwidth
    return _state(model, x)


def _stresses(model, q):
    kappa, twist = model.curvatures(q)
    return rod_stresses(model.network, model.section, model.axial_strain(q), kappa, twist)


# The turning angle a = l / R (to leading order) of chords l on a circle of radius R gives
# |kappa_b| / l = 2 tan(a/2) / (2 R sin(a/2)) = 1 / (R cos(a/2)): relative error a²/8,
# 1.25e-5 with 200 edges on a 1 m rod.
CIRCLE_RTOL = 1.3e-5


@pytest.mark.parametrize(
    "section, fibre",
    [(Section(), 0.01), (TUBE, 0.005)],
    ids=["circle", "tube"],
)
def test_rod_bent_to_a_circle_has_sigma_e_c_over_r(section, fibre):
    model = CentrelineModel(_rod(), section)
    s = _stresses(model, _bent(model, "out"))
    interior = s.bending[1:-1]
    exact = section.youngs_modulus * fibre / RADIUS
    assert np.abs(interior / exact - 1).max() < CIRCLE_RTOL
    turning = 2 * np.arcsin(model.network.rest_lengths[0] / (2 * RADIUS))
    assert interior == pytest.approx(exact / np.cos(turning / 2), rel=1e-9)
    assert s.rod_min_bending_radius[0] == pytest.approx(RADIUS, rel=CIRCLE_RTOL)
    assert np.abs(s.axial).max() < 1e-6 * exact  # chords keep their rest length
    if section.has_strength:
        assert s.max_utilisation == pytest.approx(exact / section.bending_strength, rel=CIRCLE_RTOL)


@pytest.mark.parametrize(
    "plane, fibre, stiffness",
    [("out", 0.001, 0.004 * 0.002**3 / 12), ("in", 0.002, 0.002 * 0.004**3 / 12)],
    ids=["out of plane: weak axis", "in plane: strong axis"],
)
def test_rectangle_frame_bends_the_weak_axis_out_of_the_grid(plane, fibre, stiffness):
    """m1 starts normal to the flat grid: bending out of it meets E b h³/12 and the fibre at
    h/2; bending in its plane meets E h b³/12 and the fibre at b/2."""
    model = FullModel(_rod(), RECTANGLE)
    q = _bent(model, plane)
    model.commit(q)
    s = _stresses(model, q)
    exact = RECTANGLE.youngs_modulus * fibre / RADIUS
    assert np.abs(s.bending[1:-1] / exact - 1).max() < CIRCLE_RTOL
    length = model.network.rest_lengths.sum()
    energy = 0.5 * RECTANGLE.youngs_modulus * stiffness * length / RADIUS**2
    assert model.energies(q)["bend"] == pytest.approx(energy, rel=2e-2)  # ends: half cells
    assert s.max_utilisation == pytest.approx(exact / RECTANGLE.bending_strength, rel=CIRCLE_RTOL)


def test_rectangle_bending_is_that_of_the_ellipse_with_the_same_stiffnesses():
    """The full model sees a section only through EA, EI1, EI2 and GJ: an ellipse with the
    rectangle's (EI1, EI2) has the same bending energy in any state."""
    i1, i2 = RECTANGLE.second_moments
    ratio = np.sqrt(i2 / i1)  # radius / radius_2
    radius_2 = (4 * i1 / (np.pi * ratio)) ** 0.25
    ellipse = Section(youngs_modulus=11e9, radius=ratio * radius_2, radius_2=radius_2)
    np.testing.assert_allclose(ellipse.EI, RECTANGLE.EI, rtol=1e-12)
    rng = np.random.default_rng(0)
    network = _rod()
    x = network.rest_positions + 0.01 * rng.standard_normal((network.n_nodes, 3))
    theta = 0.3 * rng.standard_normal(network.n_edges)
    energies = []
    for section in (RECTANGLE, ellipse):
        model = FullModel(network, section)
        energies.append(model.energies(_state(model, x, theta))["bend"])
    assert energies[0] == pytest.approx(energies[1], rel=1e-12)


def test_uniform_twist_of_a_straight_rod():
    """theta growing linearly by phi per edge: twist rate phi / l, torque GJ phi / l, shear
    T / W_t; for a circle tau = G r phi / l."""
    network = _rod()
    phi = 1e-3
    order = np.argsort(network.rest_positions[network.edges[:, 0], 0])
    theta = np.zeros(network.n_edges)
    theta[order] = phi * np.arange(network.n_edges)
    for section in (Section(), RECTANGLE):
        model = FullModel(network, section)
        q = _state(model, network.rest_positions, theta)
        s = _stresses(model, q)
        rate = phi / network.rest_lengths[0]
        tau = section.GJ * rate / section.torsion_modulus
        assert s.shear[1:-1] == pytest.approx(tau, rel=1e-9)
        energy = 0.5 * section.GJ * rate**2 * network.voronoi_lengths.sum()
        assert model.energies(q)["twist"] == pytest.approx(energy, rel=1e-9)
        assert np.abs(s.bending).max() < 1e-9 * s.shear.max()
    circle = Section()
    assert circle.GJ * rate / circle.torsion_modulus == pytest.approx(
        circle.G * 0.01 * rate, rel=1e-12
    )


@pytest.mark.parametrize(
    "ratio, k1, k2",
    [(1.0, 0.1406, 0.208), (2.0, 0.229, 0.246), (10.0, 0.312, 0.312)],
)
def test_rectangle_torsion_matches_timoshenko_table(ratio, k1, k2):
    """Timoshenko & Goodier, Theory of Elasticity, table of section 109: J = k1 a c³ and
    tau_max = T / (k2 a c²) for sides a >= c (3 digits)."""
    a, c = ratio * 0.01, 0.01
    j, w = rectangle_torsion(a, c)
    assert j / (a * c**3) == pytest.approx(k1, abs=6e-4)
    assert w / (a * c**2) == pytest.approx(k2, abs=6e-4)
    assert rectangle_torsion(c, a) == (j, w)


def test_section_properties_of_each_shape():
    r, t = 0.005, 0.001
    assert TUBE.area == pytest.approx(np.pi * (r**2 - (r - t) ** 2))
    assert TUBE.EI[0] == pytest.approx(TUBE.youngs_modulus * np.pi * (r**4 - (r - t) ** 4) / 4)
    assert TUBE.torsion_modulus == pytest.approx(np.pi * (r**4 - (r - t) ** 4) / (2 * r))
    assert TUBE.isotropic and not RECTANGLE.isotropic
    assert RECTANGLE.fibre_distances == (0.001, 0.002)
    assert Section(radius_2=0.005).fibre_distances == (0.005, 0.01)
    assert Section() == Section(radius=0.01)


@pytest.mark.parametrize(
    "kwargs, key",
    [
        ({"shape": "triangle"}, "shape"),
        ({"shape": "rectangle", "width": 0.01}, "height"),
        ({"shape": "rectangle", "width": -0.01, "height": 0.01}, "width"),
        ({"shape": "rectangle", "radius": 0.01, "width": 0.01, "height": 0.01}, "radius"),
        ({"shape": "tube", "radius": 0.01}, "wall_thickness"),
        ({"shape": "tube", "radius": 0.01, "wall_thickness": 0.02}, "wall_thickness"),
        ({"radius": 0.0}, "radius"),
        ({"bending_strength": -1.0}, "bending_strength"),
        ({"shear_strength": 1e6}, "bending_strength"),
        ({"shear_modulus": 0.0}, "shear_modulus"),
    ],
)
def test_bad_sections_are_refused_naming_the_key(kwargs, key):
    with pytest.raises(ValueError, match=f"section {key}"):
        Section(**kwargs)


@pytest.mark.parametrize(
    "name, least",
    [("hemisphere", 1 / 0.5), ("semi-ellipsoid", 0.2 / 0.5**2), ("gaussian", 0.0)],
)
def test_least_curvature_of_the_paper_targets(name, least):
    """A sphere bends every curve on it to 1/R; the semi-ellipsoid's least normal curvature
    is c/a² at its apex; the Gaussian has saddle-shaped flanks, so no bound."""
    assert least_curvature(paper_target(name)) == pytest.approx(least, rel=1e-6, abs=1e-12)
    bound = least_utilisation(PRESETS["paper-rod"].section, paper_target(name))
    assert bound == pytest.approx(1e9 * 0.01 * least / 1e7, rel=1e-6, abs=1e-12)

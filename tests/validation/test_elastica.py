"""Single pinned-pinned rod against the inextensible Euler elastica."""

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

from gridshell.mechanics.network import single_rod_network
from gridshell.mechanics.section import Section
from gridshell.simulation import SimulationSettings, simulate_network


def elastica_parameter(ratio: float) -> float:
    """m = k² of the first pinned-pinned mode with end distance D/L = ratio:
    D/L = 2 E(m)/K(m) - 1 (complete elliptic integrals)."""
    return brentq(lambda m: 2 * ellipe(m) / ellipk(m) - 1 - ratio, 1e-12, 1 - 1e-12)


def elastica_height(ratio: float) -> float:
    """Midpoint height h/L = k/K(m) of the first pinned-pinned mode."""
    m = elastica_parameter(ratio)
    return np.sqrt(m) / ellipk(m)


def buckled_rod(ratio: float, n_edges: int, section: Section):
    """The simulated pinned-pinned rod of length 1 m with end distance ``ratio``."""
    shift = (1 - ratio) / 2
    net = single_rod_network(
        [0, 0, 0], [1, 0, 0], n_edges, final_start=[shift, 0, 0], final_end=[1 - shift, 0, 0]
    )
    # (no stability assertion: a pinned arch may swing about its end-to-end axis, a zero mode)
    result = simulate_network(net, SimulationSettings(section=section, force_rtol=1e-9))
    assert result.converged, result.reason
    return result


def buckled_height(ratio: float, n_edges: int, section: Section) -> float:
    return buckled_rod(ratio, n_edges, section).positions[:, 2].max()


@pytest.mark.parametrize("ratio", [0.8, 0.6])
def test_paper_rod_matches_elastica(ratio):
    """The paper's rod (E = 1 GPa, r = 1 cm, L = 1 m), 80 edges: within 0.5 %."""
    h = buckled_height(ratio, 80, Section())
    assert h == pytest.approx(elastica_height(ratio), rel=5e-3)


@pytest.mark.parametrize("ratio", [0.8, 0.6])
def test_error_falls_with_refinement(ratio):
    """A slender rod (r = 1 mm, axial strain ~1e-6) isolates the discretisation error."""
    exact = elastica_height(ratio)
    errors = [abs(buckled_height(ratio, n, Section(radius=1e-3)) / exact - 1) for n in (10, 20, 40)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 5e-4
    assert errors[0] / errors[2] > 8  # second order: about 16


@pytest.mark.parametrize("ratio", [0.8, 0.6])
def test_peak_bending_stress_and_thrust_match_elastica(ratio):
    """theta'' + w² sin(theta) = 0 with w = 2 K(m) / L: the largest curvature, at midspan, is
    2 k w, so sigma_b = E r 4 k K / L; the thrust P = EI w², along the rod at midspan, gives
    sigma_a = -P / A there."""
    section = Section(radius=1e-3, bending_strength=1e7)
    m = elastica_parameter(ratio)
    w = 2 * ellipk(m)
    stresses = buckled_rod(ratio, 40, section).stresses
    bending = section.youngs_modulus * section.radius * 2 * np.sqrt(m) * w
    assert stresses.bending.max() == pytest.approx(bending, rel=2e-3)
    assert stresses.axial.min() == pytest.approx(-section.EI[0] * w**2 / section.area, rel=2e-3)
    assert stresses.rod_min_bending_radius[0] == pytest.approx(1 / (2 * np.sqrt(m) * w), rel=2e-3)
    assert stresses.max_utilisation == pytest.approx(
        (bending + section.EI[0] * w**2 / section.area) / 1e7, rel=2e-3
    )


def test_a_lath_buckles_about_its_weak_axis_and_swapping_its_sides_costs_b_over_h_squared():
    """A b x h lath (b = 2 h) pushed up buckles out of the grid's plane about its weak axis.
    Swapped (h = 2 b) the same elastica is (b/h)^2 = 4 times stiffer and no longer stable:
    bending in the plane, now the weak axis, is cheaper (the pinned arch's swing about its
    end-to-end axis is a zero mode, so the weak-axis state is stable only to round-off)."""
    shapes = []
    for width, height in ((0.004, 0.002), (0.002, 0.004)):
        section = Section(shape="rectangle", width=width, height=height)
        shift = 0.1
        net = single_rod_network(
            [0, 0, 0], [1, 0, 0], 40, final_start=[shift, 0, 0], final_end=[1 - shift, 0, 0]
        )
        settings = SimulationSettings(section=section, force_rtol=1e-9, smallest_eigenvalue=True)
        result = simulate_network(net, settings)
        assert result.converged and result.model == "full", result.reason
        shapes.append(result)
    weak, strong = shapes
    assert strong.energies["bend"] / weak.energies["bend"] == pytest.approx(4.0, rel=1e-3)
    np.testing.assert_allclose(strong.positions, weak.positions, atol=1e-4)
    assert weak.positions[:, 2].max() == pytest.approx(elastica_height(0.8), rel=5e-3)
    assert abs(weak.stability.min_eigenvalue) < 1e-9
    assert strong.stability.min_eigenvalue < -1e-3

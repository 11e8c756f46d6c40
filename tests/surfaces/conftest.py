"""Shared fixtures for the target-surface tests: the four paper targets and a formula bump."""

import pytest

from gridshell.surfaces import PAPER_TARGETS, formula_target, paper_target

#: A smooth formula target over a = 0.6 m, b = 0.4 m that vanishes on the ellipse.
SMOOTH_FORMULA = "0.3*cos(pi*x/1.2)*cos(pi*y/0.8)*(1 - x**2/0.36 - y**2/0.16)"


@pytest.fixture(scope="module")
def targets():
    """The paper's four targets by name, plus ``"formula"``: the bump SMOOTH_FORMULA."""
    built = {name: paper_target(name) for name in PAPER_TARGETS}
    built["formula"] = formula_target("bump", SMOOTH_FORMULA, 0.6, 0.4)
    return built

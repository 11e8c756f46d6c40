"""The residual's gradient against central differences of the residual, for every target kind,
at points inside, on and outside the boundary and off the surface."""

import numpy as np
import pytest

from gridshell.surfaces import PAPER_TARGETS


@pytest.mark.parametrize("name", [*PAPER_TARGETS, "formula"])
def test_residual_gradient_matches_differences(targets, name):
    target = targets[name]
    rng = np.random.default_rng(7)
    points = np.column_stack(
        [
            rng.uniform(-1.2, 1.2, 40) * target.a,
            rng.uniform(-1.2, 1.2, 40) * target.b,
            rng.uniform(-0.2, 0.6, 40),
        ]
    )
    exact = target.residual_gradient(points)
    assert exact.shape == points.shape
    h = 1e-6
    fd = np.stack(
        [
            (target.residual(points + h * e) - target.residual(points - h * e)) / (2 * h)
            for e in np.eye(3)
        ],
        axis=1,
    )
    np.testing.assert_allclose(exact, fd, rtol=1e-7, atol=1e-8 * np.abs(exact).max())

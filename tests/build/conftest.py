"""Result datasets to build from: converged designs (with buckling snapshots) and a failed one,
written to netCDF and read back as the command line and the pipeline see them."""

from dataclasses import replace

import pytest

import gridshell as gs
from gridshell.io import read_dataset, simulation_dataset, write_dataset
from gridshell.mechanics.presets import rod_section
from gridshell.solvers.static import StaticSettings

SNAPSHOTS = (0.0, 0.3, 1.0)


def simulated(tmp_path_factory, name: str, **settings):
    """(path, dataset) of the paper's Table 2 design of ``name`` simulated with ``settings``."""
    design = gs.paper_design(name)
    s = gs.SimulationSettings(snapshots=SNAPSHOTS, **settings)
    path = tmp_path_factory.mktemp("results") / f"{name}.nc"
    write_dataset(simulation_dataset(gs.simulate(design, s), design, s), path)
    return path, read_dataset(path)


@pytest.fixture(scope="session")
def hemisphere(tmp_path_factory):
    return simulated(tmp_path_factory, "hemisphere")


@pytest.fixture(scope="session")
def with_strength(tmp_path_factory):
    """The paper's rod with its design strength: the dataset holds utilisation."""
    path, ds = simulated(
        tmp_path_factory, "hemisphere", section=rod_section({"preset": "paper-rod"})
    )
    assert "edge_utilisation" in ds
    return path, ds


@pytest.fixture(scope="session")
def unconverged(tmp_path_factory):
    """A solve stopped after two Newton iterations: converged = 0 with its reason."""
    path, ds = simulated(
        tmp_path_factory,
        "gaussian",
        static=replace(StaticSettings(), max_total_iterations=2),
    )
    assert not int(ds.converged)
    return path, ds


@pytest.fixture(scope="session")
def merged_ends(tmp_path_factory):
    """An asymmetric design whose x3 rods' ends are merged into their first crossings."""
    path, ds = simulated(tmp_path_factory, "semi-ellipsoid", min_end_fraction=0.95)
    assert "merged into it" in ds.attrs["merged_ends"]
    return path, ds


@pytest.fixture(scope="session")
def spring_joints(tmp_path_factory):
    """Crossings as two coincident nodes joined by a spring."""
    return simulated(tmp_path_factory, "hemisphere", joint="spring-implicit")

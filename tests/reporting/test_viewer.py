"""The interactive viewer: what it draws, and the page itself loaded offline in Debian's
headless Chromium (no console error, no request beyond the file, a screenshot that shows the
shell)."""

import io
import os
from dataclasses import replace

import matplotlib.image
import numpy as np
import pytest
from chromium import CHROMIUM, load_page  # tests/reporting/chromium.py

import gridshell as gs
from gridshell.io import simulation_dataset
from gridshell.mechanics.presets import rod_section
from gridshell.reporting.figures import rod_nodes
from gridshell.reporting.viewer import OVER_LIMIT, viewer_figure, write_viewer
from gridshell.solvers.static import StaticSettings

SNAPSHOTS = (0.0, 0.3, 1.0)


def dataset(name: str, **settings):
    design = gs.paper_design(name)
    s = gs.SimulationSettings(snapshots=SNAPSHOTS, **settings)
    return simulation_dataset(gs.simulate(design, s), design, s)


@pytest.fixture(scope="module")
def plain():
    return dataset("hemisphere")


@pytest.fixture(scope="module")
def with_utilisation():
    """The paper's rod with its design strength: the dataset holds utilisation."""
    ds = dataset("hemisphere", section=rod_section({"preset": "paper-rod"}))
    assert "edge_utilisation" in ds
    return ds


@pytest.fixture(scope="module")
def failed():
    ds = dataset("gaussian", static=replace(StaticSettings(), max_total_iterations=2))
    assert not int(ds.converged)
    return ds


def test_the_shell_is_coloured_by_utilisation_when_the_dataset_has_it(with_utilisation):
    fig = viewer_figure(with_utilisation, "design.nc")
    shell = fig.data[1]
    assert "utilisation" in shell.line.colorbar.title.text
    util, edges = with_utilisation.edge_utilisation.values, with_utilisation.edge_nodes.values
    first = rod_nodes(with_utilisation)[0]
    expected = [util[(edges == n).any(axis=1)].max() for n in first]
    np.testing.assert_allclose(shell.line.color[: len(first)], expected)
    np.testing.assert_allclose(shell.z[: len(first)], with_utilisation.positions.values[first, 2])
    assert f"max utilisation {util.max():.3g}" in fig.layout.title.text
    # viridis up to utilisation 1, red beyond (this design is over the limit)
    assert util.max() > 1 and shell.line.cmax == pytest.approx(util.max())
    stops = [stop for stop, _ in shell.line.colorscale]
    assert stops[10] == pytest.approx(1 / util.max()) and stops[-1] == 1.0
    assert shell.line.colorscale[-1][1] == OVER_LIMIT[1]


def test_without_utilisation_it_colours_by_distance_and_says_so(plain):
    fig = viewer_figure(plain, "design.nc")
    assert "distance" in fig.data[1].line.colorbar.title.text
    assert "no utilisation" in fig.data[1].line.colorbar.title.text
    assert "utilisation not available" in fig.layout.title.text
    steps = fig.layout.sliders[0].steps
    assert [s.label for s in steps] == [
        "lambda = 0",
        "lambda = 0.3",
        "lambda = 1",
        "final (coloured)",
    ]
    assert steps[0].args[0]["visible"][:5] == [True, False, True, False, False]


def test_a_failed_result_shows_the_footprint_and_the_reason_only(failed):
    fig = viewer_figure(failed, "design.nc")
    assert "not converged (gave up" in fig.layout.title.text
    assert [t.type for t in fig.data] == ["surface", "scatter", "scatter"]
    assert not fig.layout.sliders


READY = """new Promise((resolve) => {
  const start = Date.now();
  (function poll() {
    const plot = document.querySelector('.js-plotly-plot');
    const canvases = document.querySelectorAll('.gl-container canvas').length;
    if (plot && plot._fullLayout && canvases > 0) {
      const steps = (plot.layout.sliders || [{steps: []}])[0].steps;
      let chain = Promise.resolve();
      const visible = [];
      for (const step of steps) {  // each slider step, as the slider would apply it
        chain = chain.then(() => Plotly.restyle(plot, step.args[0]))
          .then(() => visible.push(plot.data.filter(t => t.visible !== false).length));
      }
      chain.then(() => resolve({traces: plot.data.length, canvases: canvases, visible: visible,
                                title: plot._fullLayout.title.text}));
      return;
    }
    if (Date.now() - start > 30000) { resolve(null); return; }
    setTimeout(poll, 100);
  })();
})"""


def saturated_share(png: bytes, left: float) -> float:
    """Share of the pixels in the left ``left`` of the image that are clearly coloured."""
    image = matplotlib.image.imread(io.BytesIO(png), format="png")[..., :3]
    part = image[:, : int(left * image.shape[1])]
    return float(((part.max(axis=-1) - part.min(axis=-1)) > 0.25).mean())


needs_chromium = pytest.mark.skipif(
    CHROMIUM is None and not os.environ.get("CI"),
    reason="no chromium (apt-get install chromium); CI installs it and never skips",
)


@needs_chromium
def test_the_page_loads_offline_without_errors_and_shows_the_shell(with_utilisation, tmp_path):
    page = write_viewer(with_utilisation, tmp_path / "viewer.html", "design.nc")
    assert page.stat().st_size > 3_000_000  # plotly.js is embedded
    report = load_page(page, READY)
    assert report.errors == [], report.errors
    assert report.requests == [page.resolve().as_uri()]  # nothing fetched beyond the file
    assert report.ready is not None, "the plot never rendered"
    assert report.ready["canvases"] >= 1 and "utilisation" in report.ready["title"]
    # target + one visible shell per slider step + 2 footprint traces
    assert report.ready["visible"] == [4] * len(SNAPSHOTS) + [4]
    assert saturated_share(report.screenshot, 0.6) > 0.02  # the WebGL scene is drawn
    print(f"chromium: {report.seconds:.1f} s")


@needs_chromium
def test_the_failed_results_page_loads_without_errors(failed, tmp_path):
    report = load_page(write_viewer(failed, tmp_path / "viewer.html", "design.nc"), READY)
    assert report.errors == [] and report.ready is not None
    assert "not converged" in report.ready["title"]


@needs_chromium
def test_the_browser_check_sees_console_errors_and_exceptions(tmp_path):
    page = tmp_path / "broken.html"
    page.write_text(
        "<html><body><script>console.error('broken on purpose');"
        "undefinedFunction();</script></body></html>"
    )
    report = load_page(page, "true")
    assert any("broken on purpose" in e for e in report.errors)
    assert any("undefinedFunction" in e for e in report.errors)

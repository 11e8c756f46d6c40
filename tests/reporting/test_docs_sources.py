"""Renderers of the documentation's generated tables that turn a run's files into Markdown."""

import pandas as pd
import pytest

import gridshell as gs
from gridshell.build import cut_list, write_cut_list
from gridshell.io import simulation_dataset
from gridshell.reporting.docs_sources import SOURCES


def test_the_cut_list_source_is_the_rods_table_of_a_cut_list(tmp_path):
    design = gs.paper_design("hemisphere")
    settings = gs.SimulationSettings()
    ds = simulation_dataset(gs.simulate(design, settings), design, settings)
    cut = cut_list(ds, "design.nc")
    (path,) = [p for p in write_cut_list(cut, tmp_path) if p.suffix == ".md"]
    render = SOURCES["timber_cutlist_hemisphere"].render
    lines = render(path).splitlines()
    assert lines[0].split("|")[1].strip() == "rod" and len(lines) == 2 + len(cut.rods)
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in lines]
    column = cells[0].index("length (mm)")
    lengths = pd.Series([float(row[column]) for row in cells[2:]])
    pd.testing.assert_series_equal(
        lengths, (1e3 * cut.rods.flat_length_m).round(1), check_names=False
    )
    bare = tmp_path / "bare.md"
    bare.write_text("| rod |\n|---|\n| 0 |\n", encoding="utf-8")
    with pytest.raises(ValueError, match="no '## Rods' section"):
        render(bare)

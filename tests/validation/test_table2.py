"""Table 2 designs re-simulated: a regression fixture, printed next to the paper's values.

Regenerate the fixture after a deliberate change of the model or its defaults with
``GRIDSHELL_REGENERATE=1 python -m pytest tests/validation/test_table2.py`` and explain the change.
"""

import json
import os
from pathlib import Path

import numpy as np
import pytest

from gridshell.design.design import paper_design, paper_reference
from gridshell.simulation import simulate

FIXTURE = Path(__file__).parents[1] / "data" / "table2.json"
CASES = [
    ("hemisphere", "polar"),
    ("paraboloid", "polar"),
    ("gaussian", "polar"),
    ("semi-ellipsoid", "polar"),
    ("semi-ellipsoid", "parametric"),
]


def measure(name: str, reading: str) -> dict:
    design = paper_design(name, reading)
    r = simulate(design)
    assert np.all(np.isfinite(r.positions))
    return {
        "converged": r.converged,
        "stable": r.stability.stable,
        "gc7_ok": r.gc7_ok,
        "z_min": r.z_min,
        "max_strain": r.max_strain,
        "fitness": r.fit.fitness,
        "fitness_printed_req": r.fit.fitness_printed_req,
        "mean_distance": r.fit.mean_distance,
        "max_distance": r.fit.max_distance,
        "reachability": design.reachability().worst_ratio,
    }


@pytest.fixture(scope="module")
def measured():
    values = {f"{n}/{r}": measure(n, r) for n, r in CASES}
    if os.environ.get("GRIDSHELL_REGENERATE"):
        FIXTURE.write_text(json.dumps(values, indent=1, sort_keys=True) + "\n")
    return values


@pytest.mark.parametrize("case", [f"{n}/{r}" for n, r in CASES])
def test_table2_regression(measured, case):
    expected = json.loads(FIXTURE.read_text())[case]
    got = measured[case]
    for key, value in expected.items():
        if isinstance(value, bool):
            assert got[key] == value, key
        else:
            assert got[key] == pytest.approx(value, rel=1e-5, abs=1e-9), key


def test_table2_all_converge_and_report_against_paper(measured, capsys):
    paper = paper_reference()["reported_fitness"]
    lines = [f"{'design':28s} {'ours':>8s} {'paper':>7s} {'mean d':>8s} {'max strain':>10s}"]
    for case, v in measured.items():
        assert v["converged"], case
        name = case.split("/")[0]
        lines.append(
            f"{case:28s} {v['fitness']:8.4f} {paper[name]['final']:7.3f} "
            f"{1e3 * v['mean_distance']:6.2f}mm {100 * v['max_strain']:9.1f}%"
        )
    with capsys.disabled():
        print("\n" + "\n".join(lines))
    # designs that pass reachability are built without stretching the rods
    for case in ("hemisphere/polar", "gaussian/polar"):
        assert measured[case]["max_strain"] < 0.01 and measured[case]["stable"]
    # the unreachable ones can only be "built" by stretching tens of percent
    assert measured["paraboloid/polar"]["max_strain"] > 0.3

"""Job sizes (profiles/slurm/sizing.py): the request rules, the collection of a run's
benchmarks, and that the rules' resources and the profile's README equal the measured sizes."""

import importlib.util
import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

ROOT = Path(__file__).resolve().parents[2]
PROFILE = ROOT / "profiles" / "slurm"

_spec = importlib.util.spec_from_file_location("sizing", PROFILE / "sizing.py")
sizing = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(sizing)


def test_runtime_is_twice_the_cpu_time_per_thread_plus_sampling_rounded_to_5_min():
    assert sizing.runtime_min(0.0, 1) == 5
    assert sizing.runtime_min(600.0, 1) == 25  # 2 x 630 s = 21 min -> 25
    assert sizing.runtime_min(1200.0, 2) == 25
    assert sizing.runtime_min(120.0, 1) == 5  # 2 x 150 s = 5 min exactly


def test_memory_is_one_and_a_half_the_peak_rounded_to_250_mb():
    assert sizing.memory_mb(400.0) == 750
    assert sizing.memory_mb(500.0) == 750
    assert sizing.memory_mb(10.0) == 250


def _jobs(rows):
    columns = ["rule", "job", "wall_s", "cpu_s", "max_rss_mb", "threads", "simulations"]
    jobs = pd.DataFrame(rows, columns=columns).astype({"threads": str})
    return jobs.assign(nodes_per_cell=[4 if r == "inverse_design" else None for r in jobs.rule])


def test_design_memory_is_a_base_plus_a_share_per_worker():
    one = _jobs([["inverse_design", "a_10_cmaes_s0", 10, 9, 400, "1", 100]])
    two = _jobs([["inverse_design", "a_10_cmaes_s0", 10, 18, 1000, "2", 100]])
    # base 1.5 x 400; a worker's share (1000 - 400) / (2 x 400) = 0.75 of the largest base
    assert sizing.design_memory(one, two) == (750, 450)
    big = _jobs([["inverse_design", "b_26_cmaes_s0", 10, 9, 800, "1", 100]])
    assert sizing.design_memory(pd.concat([one, big]), two) == (1250, 900)
    with pytest.raises(ValueError, match="one worker and the same with several"):
        sizing.design_memory(one, one)


def test_paper_designs_scale_the_measured_cpu_per_simulation_to_the_ga_budget():
    default = _jobs(
        [
            ["inverse_design", "a_10_cmaes_s0", 50, 40, 400, "1", 200],
            ["inverse_design", "a_10_ga_s0", 50, 30, 400, "1", 100],
            ["initial_guess", "a_10", 5, 4, 300, "1", None],
        ]
    )
    workers = _jobs([["inverse_design", "a_10_cmaes_s0", 10, 18, 1000, "2", 100]])
    paper = {"search": {"threads": 4, "ga": {"population_size": 100, "max_generations": 9}}}
    table = sizing.paper_designs(default, workers, paper)
    assert list(table["design (target_rods)"]) == ["a_10"]
    assert table["CPU per simulation [s]"].iloc[0] == 0.2  # the job with more simulations
    assert table["edges per cell (measured)"].iloc[0] == 4
    assert table["simulations at most"].iloc[0] == 1000
    # 2 x (1000 x 0.2 / 4 + 30) s = 160 s -> 5 min; memory 750 + 4 x 450
    assert table["runtime [min]"].iloc[0] == 5
    assert table["mem_mb"].iloc[0] == 750 + 4 * 450


def test_collect_reads_benchmarks_logs_and_histories(tmp_path):
    rules = tmp_path / "workflow" / "rules"
    rules.mkdir(parents=True)
    (rules / "x.smk").write_text(
        "rule inverse_design:\n    threads: search_threads\n"
        "rule initial_guess:\n    output: 'x'\n    threads: 1\n"
    )
    bench = tmp_path / "results" / "benchmarks"
    header = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
    for folder, stem, values in (
        ("design", "a_10_cmaes_s0", "12.5\t0:00:12\t500.0\t0\t0\t0\t0\t0\t90\t20.0\n"),
        ("initial", "a_10", "3.0\t0:00:03\t300.0\t0\t0\t0\t0\t0\t90\t2.5\n"),
    ):
        (bench / folder).mkdir(parents=True)
        (bench / folder / f"{stem}.tsv").write_text(header + values)
    (bench / "design" / "b_10_cmaes_s0.tsv").write_text(header + values)
    logs = tmp_path / "results" / "logs" / "design"
    logs.mkdir(parents=True)
    start = "design run: target a, 10 rods, optimizer cmaes, seed 0, budget x, 2 worker(s)\n"
    (logs / "a_10_cmaes_s0.log").write_text(start)
    (logs / "b_10_cmaes_s0.log").write_text(start + "resuming from x after generation 3\n")
    (tmp_path / "results" / "design").mkdir()
    settings = json.dumps({"fitness": {"simulation": {"nodes_per_cell": 2}}})
    xr.Dataset(
        {"n_simulations": ("generation", np.array([4, 9]))}, attrs={"settings": settings}
    ).to_netcdf(tmp_path / "results" / "design" / "a_10_cmaes_s0.nc")
    jobs = sizing.collect(tmp_path)
    assert list(jobs.job) == ["a_10_cmaes_s0", "a_10"]  # the resumed design job is left out
    jobs = jobs.set_index("rule")
    assert jobs.loc["inverse_design", "threads"] == "2"
    assert jobs.loc["inverse_design", "simulations"] == 9
    assert jobs.loc["inverse_design", "nodes_per_cell"] == 2
    assert jobs.loc["inverse_design", "cpu_s"] == 20.0
    assert jobs.loc["initial_guess", "threads"] == "1"
    assert jobs.loc["initial_guess", "max_rss_mb"] == 300.0


def test_a_later_measurement_replaces_the_same_job(tmp_path):
    first, second = tmp_path / "a.csv", tmp_path / "b.csv"
    first.write_text("# first\nrule,job,cpu_s,threads\nx,j1,1.0,1\nx,j2,2.0,1\n")
    second.write_text("# second\nrule,job,cpu_s,threads\nx,j2,5.0,1\n")
    jobs = sizing.read(first, second).set_index("job")
    assert jobs.cpu_s.to_dict() == {"j1": 1.0, "j2": 5.0}


def _rule_resources() -> dict[str, dict[str, str]]:
    """``runtime`` and ``mem_mb`` of every rule in workflow/rules/*.smk, as written."""
    text = "\n".join(p.read_text() for p in sorted((ROOT / "workflow" / "rules").glob("*.smk")))
    out = {}
    for block in re.split(r"^(?=rule )", text, flags=re.MULTILINE):
        name = re.match(r"rule (\w+):", block)
        if name:
            found = dict(re.findall(r"^\s+(runtime|mem_mb)=(.+?),?$", block, re.MULTILINE))
            out[name.group(1)] = found
    return out


@pytest.fixture(scope="module")
def measured():
    return sizing.read(*sizing.DEFAULT_RUNS), sizing.read(sizing.WORKERS_RUN)


def test_rules_request_the_measured_sizes(measured):
    table = sizing.requests(*measured).set_index("rule")
    base, per_worker = sizing.design_memory(*measured)
    resources = _rule_resources()
    assert set(table.index) <= set(resources)
    for rule, row in table.iterrows():
        assert resources[rule]["runtime"] == str(row["runtime [min]"]), rule
        expected = (
            f"lambda wildcards, threads: {base} + {per_worker} * threads"
            if rule == "inverse_design"
            else row["mem_mb"]
        )
        assert resources[rule]["mem_mb"] == expected, rule


def test_readme_shows_the_measured_sizes():
    text = (PROFILE / "README.md").read_text()
    block = sizing.BLOCK.search(text)
    assert block, "profiles/slurm/README.md lacks the <!-- sizing --> block"
    expected = sizing.table_text(list(sizing.DEFAULT_RUNS), sizing.WORKERS_RUN)
    assert block[0] == f"<!-- sizing -->\n{expected}<!-- end sizing -->", (
        "run: python profiles/slurm/sizing.py table --write"
    )

"""The smoke study on a real single-host SLURM cluster (start-slurm.sh beside this file).

Every job is submitted with sbatch through profiles/slurm (with the test cluster's overrides in
tests/cluster/profile), in a temporary copy of the workflow. The netCDF values equal those of a
local ``snakemake -c2`` run of the same config; the hemisphere GA design job, cancelled with
scancel after its first generations, resumes from its last complete generation on the next
invocation; the daemons started for the test are gone afterwards.

Needs root and Debian's slurmctld, slurmd, slurm-client and munge (.ci/run installs them).
Outside CI a machine without them skips these tests and says why; under CI=true they fail.
"""

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

pytestmark = pytest.mark.cluster

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
SNAKEMAKE = Path(sys.executable).with_name("snakemake")
TOOLS = ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "scancel", "sinfo", "sacct")
WORKFLOW = ("Snakefile", "workflow", "config", "profiles")
SMOKE = ["--configfile", "config/smoke.yaml"]
SLURM = ["--profile", "profiles/slurm", "--profile", str(HERE / "profile"), *SMOKE]
CANCELLED = "hemisphere_10_ga_s0"
TIMEOUT = 1200  # s, one snakemake invocation

# What may differ between two runs of the same config: measured clocks (every variable or
# attribute whose name says "time", and the accuracy study's Pareto fronts over measured
# time), the load average, the `history` attribute (date and command line), and the pickled
# optimiser state (it holds the CMA-ES strategy's own timer).
CLOCKED = re.compile(r"time|^on_front|^load_average|^history$|^optimizer_state$")


def _unavailable() -> str | None:
    missing = [tool for tool in TOOLS if shutil.which(tool) is None]
    if missing:
        return (
            f"no SLURM here ({', '.join(missing)} not found): "
            "apt-get install slurmctld slurmd slurm-client munge"
        )
    if os.geteuid() != 0:
        return "the test cluster runs slurmd as root; run as root"
    return None


@pytest.fixture(scope="module")
def cluster():
    """A running test cluster: the environment for its clients. Stopped afterwards by the
    PIDs start-slurm.sh recorded, also when a test or the start fails; the stop must leave
    no daemon and no job process behind."""
    reason = _unavailable()
    if reason:
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI=true but {reason}")
        pytest.skip(reason)
    # Outside pytest's temporary folders, which a concurrent pytest may prune: the PIDs in it
    # are how the cluster is stopped. .ci/run names it, to stop the cluster if pytest dies.
    state = Path(
        os.environ.get("GRIDSHELL_TEST_SLURM_DIR") or tempfile.mkdtemp(prefix="gridshell-slurm-")
    )
    try:
        start = subprocess.run(
            ["bash", HERE / "start-slurm.sh", state], capture_output=True, text=True, timeout=120
        )
        assert start.returncode == 0, start.stdout + start.stderr
        env = dict(os.environ, SLURM_CONF=str(state / "slurm.conf"))
        env["PATH"] = f"{state / 'bin'}{os.pathsep}{env['PATH']}"
        yield env
    finally:
        stop = subprocess.run(
            ["bash", HERE / "stop-slurm.sh", state], capture_output=True, text=True, timeout=120
        )
        pids = state / "pids"
        recorded = (
            [int(line.split()[0]) for line in pids.read_text().splitlines()]
            if pids.exists()
            else []
        )
        alive = [pid for pid in recorded if Path(f"/proc/{pid}").exists()]
        assert stop.returncode == 0 and not alive, stop.stdout + stop.stderr + f"alive: {alive}"
        if "GRIDSHELL_TEST_SLURM_DIR" not in os.environ:
            shutil.rmtree(state)


def workflow_copy(folder: Path) -> Path:
    """The workflow (Snakefile, workflow/, config/, profiles/) copied into ``folder``, so the
    runs never touch the checkout's results/."""
    folder.mkdir()
    for name in WORKFLOW:
        source = ROOT / name
        if source.is_dir():
            shutil.copytree(source, folder / name)
        else:
            shutil.copy2(source, folder / name)
    return folder


def snakemake(folder: Path, *args, env=None) -> subprocess.Popen:
    return subprocess.Popen(
        [str(SNAKEMAKE), *args],
        cwd=folder,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def finish(proc: subprocess.Popen) -> tuple[int, str]:
    out, _ = proc.communicate(timeout=TIMEOUT)
    return proc.returncode, out


def excerpt(out: str) -> str:
    """What a failed run said: from its first traceback or error on, else its last lines."""
    found = [i for i in (out.find("Traceback"), out.find("Error in rule")) if i >= 0]
    return out[min(found) :][:6000] if found else out[-3000:]


def generations(history: Path) -> int:
    """Complete generations in a design history (0 while it cannot be read)."""
    try:
        with xr.open_dataset(history) as ds:
            return ds.sizes["generation"]
    except (OSError, ValueError, KeyError):
        return 0


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    """The smoke study run locally (snakemake -c2): the values to match."""
    folder = workflow_copy(tmp_path_factory.mktemp("local") / "wf")
    code, out = finish(snakemake(folder, "-c2", *SMOKE))
    assert code == 0, excerpt(out)
    return folder


@pytest.fixture(scope="module")
def slurm_run(cluster, local_run, tmp_path_factory):
    """The smoke study through SLURM in two invocations: in the first, the hemisphere GA design
    job is cancelled with scancel once its partial history holds a complete generation; the
    second finishes the study. Returns the folder, both outputs and the cancelled job's id and
    generations."""
    folder = workflow_copy(tmp_path_factory.mktemp("slurm_run") / "wf")
    partial = folder / "results" / "design" / "partial"
    slurm_logs = folder / ".snakemake" / "slurm_logs" / "rule_inverse_design"
    final = folder / "results" / "design" / f"{CANCELLED}.nc"
    proc = snakemake(folder, *SLURM, env=cluster)
    job = None
    deadline = time.monotonic() + TIMEOUT
    while proc.poll() is None and job is None and time.monotonic() < deadline:
        logs = sorted(slurm_logs.glob("hemisphere_10_ga_0/*.log"))
        histories = sorted(partial.glob(f"{CANCELLED}-*.nc"))
        if logs and histories and generations(histories[0]) >= 1 and not final.exists():
            job = logs[0].stem
            subprocess.run(["scancel", job], env=cluster, check=True)
        time.sleep(0.1)
    first_code, first = finish(proc)
    assert job is not None, f"the GA design job ended before it could be cancelled:\n{first}"
    kept = sorted(partial.glob(f"{CANCELLED}-*.nc"))
    at_cancel = generations(kept[0]) if kept else 0
    finished_before_resume = final.exists()
    second_code, second = finish(snakemake(folder, *SLURM, env=cluster))
    assert second_code == 0, excerpt(second)
    return {
        "folder": folder,
        "first": (first_code, first),
        "second": second,
        "job": job,
        "generations_at_cancel": at_cancel,
        "finished_before_resume": finished_before_resume,
    }


def local_jobs(folder: Path) -> list[str]:
    """The rule of every job a local run executed (its Snakemake log), the target rule aside."""
    log = max((folder / ".snakemake" / "log").glob("*.snakemake.log")).read_text()
    rules = re.findall(r"^local(?:rule|checkpoint) (\w+):$", log, re.MULTILINE)
    return [rule for rule in rules if rule != "all"]


def test_every_job_went_through_sbatch(slurm_run, local_run):
    """Every rule that the local run executed ran as SLURM jobs (their sbatch logs are kept),
    at least as many jobs as there, and the second invocation finished the study."""
    folder = slurm_run["folder"]
    logs = folder / ".snakemake" / "slurm_logs"
    rules = {p.name.removeprefix("rule_") for p in logs.iterdir()}
    local = local_jobs(local_run)
    assert {"inverse_design", "reference_simulation", "solver_study"} <= set(local)
    assert rules == set(local)
    jobs = list(logs.rglob("*.log"))
    output = slurm_run["first"][1] + slurm_run["second"]
    assert len(jobs) == output.count("has been submitted with SLURM jobid") > len(local)
    assert re.search(r"^(\d+) of \1 steps \(100%\) done$", slurm_run["second"], re.MULTILINE)


def test_status_comes_from_squeue_without_accounting(slurm_run, cluster):
    """The cluster has no accounting database (sacct fails), so the plugin asked squeue for
    the job states: it says so when it reports the cancelled job, and the study finished."""
    sacct = subprocess.run(["sacct"], env=cluster, capture_output=True, text=True)
    assert sacct.returncode != 0 and "accounting storage is disabled" in sacct.stderr
    first = slurm_run["first"][1]
    assert f"SLURM-job '{slurm_run['job']}' failed, SLURM status is: 'CANCELLED'" in first
    assert "(status command is not 'sacct')" in first


def test_cancelled_design_job_resumes_from_its_last_generation(slurm_run, local_run):
    """The cancelled job stopped the first invocation before it wrote its outputs, leaving a
    partial history of n complete generations; the next invocation resumed after generation
    n - 1. (On a fast machine the cancel may land after the search's last generation, while
    the job finishes the design: then n is every generation and only that last step reruns.)"""
    code, first = slurm_run["first"]
    assert code != 0 and f"SLURM-job '{slurm_run['job']}' failed" in first, excerpt(first)
    assert not slurm_run["finished_before_resume"]
    n = slurm_run["generations_at_cancel"]
    with xr.open_dataset(local_run / f"results/design/{CANCELLED}.nc") as whole:
        total = whole.sizes["generation"]
    assert 1 <= n <= total, (n, total)
    log = (slurm_run["folder"] / f"results/logs/design/{CANCELLED}.log").read_text()
    assert f"after generation {n - 1} ({n} generations read)" in log, log


def differences(a: Path, b: Path) -> list[str]:
    """Variables and attributes of two netCDF files whose values differ, clocks excepted."""
    problems = []
    with xr.open_dataset(a) as x, xr.open_dataset(b) as y:
        names = set(x.variables) | set(y.variables)
        for name in sorted(n for n in names if not CLOCKED.search(n)):
            if name not in x.variables or name not in y.variables:
                problems.append(f"{name}: in one file only")
                continue
            u, v = x[name].values, y[name].values
            nan = u.dtype.kind in "fc" and v.dtype.kind in "fc"
            if u.shape != v.shape or not np.array_equal(u, v, equal_nan=nan):
                problems.append(f"{name}: values differ")
        attrs = set(x.attrs) | set(y.attrs)
        for name in sorted(n for n in attrs if not CLOCKED.search(n)):
            if str(x.attrs.get(name)) != str(y.attrs.get(name)):
                problems.append(f"attribute {name}: {x.attrs.get(name)} != {y.attrs.get(name)}")
    return problems


def test_outputs_equal_the_local_run(slurm_run, local_run):
    local = sorted(p.relative_to(local_run) for p in (local_run / "results").rglob("*.nc"))
    remote = sorted(
        p.relative_to(slurm_run["folder"]) for p in (slurm_run["folder"] / "results").rglob("*.nc")
    )
    assert local == remote
    assert len(local) >= 13
    problems = {
        str(rel): diff
        for rel in local
        if (diff := differences(local_run / rel, slurm_run["folder"] / rel))
    }
    assert not problems, problems


def test_a_machine_without_slurm_is_told_what_to_install(monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda tool: None if tool == "slurmd" else tool)
    reason = _unavailable()
    assert "slurmd not found" in reason and "apt-get install" in reason

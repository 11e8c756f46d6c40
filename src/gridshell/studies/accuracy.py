"""Speed against accuracy of one forward solve, and its cost against the rod count.

For each of the four Table 2 designs (:func:`gridshell.design.design.paper_design`) the knobs that
trade speed for accuracy are swept one at a time around the current default (static solver,
centreline model, shared-node joints, ``nodes_per_cell`` 4, ``force_rtol`` 1e-7): edges per
grid cell, Newton force tolerance, the static continuation (first step, growth), the joint
method, the model and the dynamic solver with its time step; plus a ``nodes_per_cell`` x
``force_rtol`` grid for the static solver. Every run is timed (median wall and CPU time of a
few repeats of :func:`gridshell.simulation.simulate.simulate`, network construction included, after
a numba warm-up) and compared with a fine, tightly converged static reference:

- max and RMS node distance (m) at equal rest arc length, to the nearest mirror image of the
  reference (:func:`gridshell.simulation.comparison.mirror_node_distances`);
- fitness error |fitness - fitness_ref| of eq. (22), absolute and relative to fitness_ref.

Runs are *ok* (converged, stable equilibrium), *unstable* (converged to an equilibrium the
stability certificate rejects) or *failed* (no convergence, blow-up); failed runs keep their
time to failure and the solver's reason, with NaN errors; only ok runs enter the Pareto fronts
and the choice of a default.

The default is chosen from the data (:func:`choose_default`): the cheapest setting whose max
node distance and relative fitness error are at most the study's thresholds on every target the
optimiser can rank, i.e. whose reference design is admissible (strain within the optimiser's
strain limit, stable, above ground); designs beyond the strain limit get an infinite fitness
whatever their accuracy. A cost study times the default static setting on the area-based
initial designs of one target for several rod counts and fits power laws of time against free
DOFs and against rods.
"""

from __future__ import annotations

import json
import os
import re
import time
from dataclasses import asdict, dataclass, fields, replace
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

import gridshell
from gridshell.design.design import Design, paper_design
from gridshell.design.genes import check_rods_per_direction
from gridshell.design.initial_guess import initial_genes
from gridshell.io.datasets import cf_variable, fitness_units, to_json, write_dataset
from gridshell.mechanics.symmetry import symmetry_group
from gridshell.optimize.evaluation import FitnessSettings
from gridshell.reporting.figures import save_figure
from gridshell.reporting.tables import write_table
from gridshell.simulation.comparison import mirror_node_distances
from gridshell.simulation.simulate import SimulationResult, SimulationSettings, simulate
from gridshell.solvers.dynamic import DynamicSettings
from gridshell.solvers.static import StaticSettings
from gridshell.surfaces.targets import PAPER_TARGETS, paper_target

STATUSES = ("ok", "unstable", "failed")
OK, UNSTABLE, FAILED = range(3)
KNOBS = (
    "default",
    "nodes_per_cell",
    "force_rtol",
    "first_step",
    "growth",
    "joint",
    "model",
    "solver",
    "grid",
)
KNOB_LABELS = {
    "default": "default",
    "nodes_per_cell": "edges per cell K",
    "force_rtol": "force tolerance",
    "first_step": "first step",
    "growth": "step growth",
    "joint": "joint (spring-implicit)",
    "model": "full model",
    "solver": "dynamic solver (dt, joint)",
    "grid": "K x force tolerance grid",
}
KNOB_COLOURS = {
    "default": "black",
    "nodes_per_cell": "#4c72b0",
    "force_rtol": "#dd8452",
    "first_step": "#55a868",
    "growth": "#8172b3",
    "joint": "#c44e52",
    "model": "#937860",
    "solver": "#da8bc3",
    "grid": "#8c8c8c",
}
_DEFAULT = SimulationSettings()


@dataclass(frozen=True)
class Setting:
    """One point of the sweep: the knobs of a forward solve (``dt`` in s; the static knobs are
    left at their defaults for the dynamic solver and ``dt`` for the static one)."""

    solver: str = _DEFAULT.solver
    model: str = "centreline"  # what 'auto' picks for the paper's round rods
    joint: str = _DEFAULT.joint
    nodes_per_cell: int = _DEFAULT.nodes_per_cell
    force_rtol: float = _DEFAULT.force_rtol
    first_step: float = StaticSettings.first_step
    growth: float = StaticSettings.growth
    dt: float = DynamicSettings.dt

    def simulation_settings(self) -> SimulationSettings:
        """The :class:`~gridshell.simulation.simulate.SimulationSettings` of this point."""
        return SimulationSettings(
            solver=self.solver,
            model=self.model,
            joint=self.joint,
            nodes_per_cell=self.nodes_per_cell,
            force_rtol=self.force_rtol,
            static=replace(_DEFAULT.static, first_step=self.first_step, growth=self.growth),
            dynamic=replace(_DEFAULT.dynamic, dt=self.dt),
        )

    @property
    def label(self) -> str:
        """Short text, e.g. ``static centreline shared K=4 rtol=1e-07 step0=0.2 growth=5``."""
        head = (
            f"{self.solver} {self.model} {self.joint} K={self.nodes_per_cell} "
            f"rtol={self.force_rtol:.0e}"
        )
        if self.solver == "static":
            return f"{head} step0={self.first_step:g} growth={self.growth:g}"
        return f"{head} dt={self.dt:g}"


DEFAULT_SETTING = Setting()


@dataclass(frozen=True)
class AccuracyStudy:
    """What to run. One-at-a-time sweeps around ``Setting()`` (the library default):
    ``nodes_per_cell`` (edges per grid cell), ``force_rtol`` (Newton tolerance / (EI / L²)),
    ``first_steps`` and ``growths`` of the static continuation, spring-implicit joints at
    ``spring_nodes_per_cell``, the full model at ``full_nodes_per_cell``, the dynamic solver at
    ``dynamic_nodes_per_cell`` for each of ``dynamic_dts`` (s) and with each of
    ``dynamic_joints``; and the static grid ``grid_nodes_per_cell`` x ``grid_force_rtol``.

    Reference: static, ``reference_nodes_per_cell`` and ``reference_force_rtol``; a second
    solve at ``check_nodes_per_cell`` estimates its own error. ``repeats`` timed solves per
    setting after an untimed one (``slow_repeats`` and no untimed one for the dynamic solver
    and the full model: their kernels are warm and a run costs 0.1-4 s). Thresholds:
    ``max_distance`` (m) and ``fitness_rtol`` (fitness error / fitness_ref);
    ``front_resolution``: errors within this relative margin count as equal on the Pareto
    fronts (see :func:`pareto_front`). ``strain_limit``: reference designs above
    it are not rankable by the optimiser (its own limit). Cost study: designs of
    ``scaling_target`` with ``rods_per_direction`` rods per direction, ``scaling_repeats``
    timed solves each."""

    targets: tuple[str, ...] = PAPER_TARGETS
    nodes_per_cell: tuple[int, ...] = (1, 2, 3, 4, 6, 8, 12, 16, 24, 32)
    force_rtol: tuple[float, ...] = (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10)
    first_steps: tuple[float, ...] = (0.05, 0.1, 0.2, 0.5, 1.0)
    growths: tuple[float, ...] = (1.5, 2.0, 5.0, 10.0)
    spring_nodes_per_cell: tuple[int, ...] = (2, 4, 8)
    full_nodes_per_cell: tuple[int, ...] = (2, 4, 8)
    dynamic_nodes_per_cell: int = 4
    dynamic_dts: tuple[float, ...] = (1e-2, 2e-2, 5e-2, 1e-1)
    dynamic_joints: tuple[str, ...] = ("spring-explicit",)
    grid_nodes_per_cell: tuple[int, ...] = (1, 2, 4, 8)
    grid_force_rtol: tuple[float, ...] = (1e-2, 1e-4, 1e-6, 1e-7, 1e-8, 1e-10)
    reference_nodes_per_cell: int = 48
    reference_force_rtol: float = 1e-11
    check_nodes_per_cell: int = 32
    repeats: int = 3
    slow_repeats: int = 2
    max_distance: float = 1e-3
    fitness_rtol: float = 1e-2
    front_resolution: float = 1e-2
    strain_limit: float = FitnessSettings.strain_limit
    scaling_target: str = "gaussian"
    rods_per_direction: tuple[int, ...] = (5, 7, 9, 11, 13)
    scaling_repeats: int = 3

    def __post_init__(self):
        unknown = [t for t in self.targets if t not in PAPER_TARGETS]
        if unknown or not self.targets:
            raise ValueError(f"unknown targets {unknown}; expected some of {PAPER_TARGETS}")
        for n in self.rods_per_direction:
            check_rods_per_direction(n)
        if min(self.repeats, self.slow_repeats, self.scaling_repeats) < 1:
            raise ValueError("repeats must be >= 1")
        if not (self.max_distance > 0 and self.fitness_rtol > 0 and self.front_resolution >= 0):
            raise ValueError(
                f"thresholds must be > 0, got max_distance={self.max_distance!r}, "
                f"fitness_rtol={self.fitness_rtol!r}, "
                f"front_resolution={self.front_resolution!r}"
            )

    @classmethod
    def quick(cls, targets: tuple[str, ...] = ("hemisphere",)) -> AccuracyStudy:
        """A few seconds per target, for tests and CI smoke: coarse sweeps, one dynamic run at
        K = 1 and one explicit-spring run (which fails), a K = 16 reference."""
        return cls(
            targets=tuple(targets),
            nodes_per_cell=(1, 2, 4),
            force_rtol=(1e-4, 1e-7),
            first_steps=(0.5,),
            growths=(),
            spring_nodes_per_cell=(2,),
            full_nodes_per_cell=(2,),
            dynamic_nodes_per_cell=1,
            dynamic_dts=(1e-1,),
            grid_nodes_per_cell=(1, 2),
            grid_force_rtol=(1e-4, 1e-7),
            reference_nodes_per_cell=16,
            check_nodes_per_cell=8,
            repeats=2,
            slow_repeats=1,
            rods_per_direction=(5, 7),
            scaling_repeats=1,
        )

    @property
    def reference(self) -> Setting:
        return Setting(
            nodes_per_cell=self.reference_nodes_per_cell, force_rtol=self.reference_force_rtol
        )


def planned_settings(study: AccuracyStudy) -> list[tuple[Setting, str]]:
    """(setting, knob) of every run, each setting once; the default comes first and a setting
    in several sweeps keeps the knob of the first."""
    d = DEFAULT_SETTING
    static = [(d, "default")]
    static += [(replace(d, nodes_per_cell=k), "nodes_per_cell") for k in study.nodes_per_cell]
    static += [(replace(d, force_rtol=r), "force_rtol") for r in study.force_rtol]
    static += [(replace(d, first_step=s), "first_step") for s in study.first_steps]
    static += [(replace(d, growth=g), "growth") for g in study.growths]
    static += [
        (replace(d, joint="spring-implicit", nodes_per_cell=k), "joint")
        for k in study.spring_nodes_per_cell
    ]
    static += [
        (replace(d, model="full", nodes_per_cell=k), "model") for k in study.full_nodes_per_cell
    ]
    static += [
        (replace(d, nodes_per_cell=k, force_rtol=r), "grid")
        for k in study.grid_nodes_per_cell
        for r in study.grid_force_rtol
    ]
    dynamic = replace(d, solver="dynamic", nodes_per_cell=study.dynamic_nodes_per_cell)
    static += [(replace(dynamic, dt=dt), "solver") for dt in study.dynamic_dts]
    static += [(replace(dynamic, joint=j), "solver") for j in study.dynamic_joints]
    seen, out = set(), []
    for setting, knob in static:
        if setting not in seen:
            seen.add(setting)
            out.append((setting, knob))
    return out


@dataclass
class Measured:
    """The last of a setting's repeated solves, with the median wall and CPU time (s) per
    solve (network construction included)."""

    result: SimulationResult
    wall_time: float
    cpu_time: float
    repeats: int


def measure(
    design: Design, settings: SimulationSettings, repeats: int, warm: bool = False
) -> Measured:
    """Solve ``design`` ``repeats`` times; median wall (``time.perf_counter``) and CPU time.
    ``warm``: one untimed solve first (first-use costs of a new network size or code path)."""
    if warm:
        simulate(design, settings)
    walls, cpus, result = [], [], None
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        result = simulate(design, settings)
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    return Measured(result, float(np.median(walls)), float(np.median(cpus)), repeats)


def _warm_up(settings: list[Setting]) -> None:
    """Load the compiled kernels of every (solver, model, joint) used, on tiny short runs (and
    the path that leaves an unstable equilibrium, on the semi-ellipsoid), untimed."""
    short = DynamicSettings(dt=0.05, total_time=0.1, actuation_time=0.1, relax_steps=1)
    hemisphere = paper_design("hemisphere")
    for kind in dict.fromkeys((s.solver, s.model, s.joint) for s in settings):
        solver, model, joint = kind
        simulate(
            hemisphere,
            SimulationSettings(
                solver=solver, model=model, joint=joint, nodes_per_cell=1, dynamic=short
            ),
        )
    simulate(paper_design("semi-ellipsoid"), SimulationSettings(nodes_per_cell=1))


def status_of(result: SimulationResult) -> int:
    """OK, UNSTABLE or FAILED (not converged or a non-finite state)."""
    if not result.converged or not np.all(np.isfinite(result.positions)):
        return FAILED
    return OK if result.stability.stable else UNSTABLE


def unknowns(result: SimulationResult) -> int:
    """Unknowns of the last Newton system: the symmetry-reduced count when the solver used one
    (parsed from ``result.symmetry``), else the free DOFs."""
    found = re.search(r"-> (\d+) unknowns", result.symmetry)
    return int(found.group(1)) if found else int(result.n_free)


def shape_errors(
    result: SimulationResult, reference: SimulationResult, group=None
) -> tuple[float, float]:
    """(max, RMS) node distance (m) to the nearest mirror image of the reference; NaN for a
    failed run."""
    if status_of(result) == FAILED:
        return np.nan, np.nan
    d = mirror_node_distances(
        result.network, result.positions, reference.network, reference.positions, group
    )
    return float(d.max()), float(np.sqrt(np.mean(d**2)))


def fit_power_law(x, y) -> tuple[float, float]:
    """Least squares on logs, ``y = c x^p``: returns (p, c); NaN for fewer than two usable
    (finite, positive) points or a single x."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    use = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    if use.sum() < 2 or np.ptp(x[use]) == 0:
        return np.nan, np.nan
    p, log_c = np.polyfit(np.log(x[use]), np.log(y[use]), 1)
    return float(p), float(np.exp(log_c))


def pareto_front(cost, error, valid=None, resolution: float = 0.0) -> np.ndarray:
    """Mask of the non-dominated points minimising both ``cost`` and ``error``.

    Point i is dominated when another valid point j is strictly cheaper with an error at most
    ``(1 + resolution)`` times that of i, or as cheap with a strictly smaller error. With
    ``resolution = 0`` this is Pareto dominance; a positive ``resolution`` also drops points
    that buy a negligible gain in error (e.g. 1e-10 relative, from a tighter force tolerance)
    with more time, so the front is a subset of the exact one. Points that are not ``valid`` or
    not finite are never on the front and dominate nothing."""
    cost, error = np.asarray(cost, dtype=float), np.asarray(error, dtype=float)
    ok = np.isfinite(cost) & np.isfinite(error)
    if valid is not None:
        ok &= np.asarray(valid, dtype=bool)
    front = ok.copy()
    for i in np.flatnonzero(ok):
        cheaper = (cost < cost[i]) & (error <= (1.0 + resolution) * error[i])
        better = (cost <= cost[i]) & (error < error[i])
        front[i] = not np.any(ok & (cheaper | better))
    return front


def _eligible(ds: xr.Dataset, max_distance: float, fitness_rtol: float) -> xr.DataArray:
    """(target, run): ok, within both thresholds (NaN compares False)."""
    return (
        (ds.status == OK)
        & (ds.max_distance <= max_distance)
        & (ds.fitness_rel_error <= fitness_rtol)
    )


def choose_default(
    ds: xr.Dataset,
    max_distance: float | None = None,
    fitness_rtol: float | None = None,
    targets=None,
) -> int | None:
    """Index along ``run`` of the cheapest setting that is ok with max node distance at most
    ``max_distance`` (m) and relative fitness error at most ``fitness_rtol`` on every target of
    ``targets`` (default: the targets the optimiser can rank, ``rankable``; all if none is);
    cost: the sum of the median wall times over those targets. None if no setting qualifies.
    Thresholds default to the study's (dataset attributes)."""
    max_distance = float(ds.attrs["max_distance_m"] if max_distance is None else max_distance)
    fitness_rtol = float(ds.attrs["fitness_rtol"] if fitness_rtol is None else fitness_rtol)
    if targets is None:
        rankable = [str(t) for t, r in zip(ds.target.values, ds.rankable.values, strict=True) if r]
        targets = rankable or [str(t) for t in ds.target.values]
    sub = ds.sel(target=list(targets))
    good = _eligible(sub, max_distance, fitness_rtol).all("target").values
    if not good.any():
        return None
    cost = sub.wall_time.sum("target").values
    candidates = np.flatnonzero(good)
    return int(candidates[np.argmin(cost[candidates])])


def run_accuracy_study(study: AccuracyStudy | None = None) -> xr.Dataset:
    """Run the sweeps on every target and the cost study; the dataset of :func:`study_dataset`.
    Raises RuntimeError if a reference does not converge."""
    study = study or AccuracyStudy()
    start, load_start = time.perf_counter(), _load()
    plan = planned_settings(study)
    _warm_up([s for s, _ in plan])
    per_target = {}
    for name in study.targets:
        per_target[name] = _run_target(study, name, plan)
    scaling = _run_scaling(study)
    return study_dataset(
        study, plan, per_target, scaling, time.perf_counter() - start, (load_start, _load())
    )


def _load() -> float:
    """1-minute load average of the machine (NaN where unknown)."""
    try:
        return float(os.getloadavg()[0])
    except OSError:
        return np.nan


def _run_target(study: AccuracyStudy, name: str, plan) -> dict:
    design = paper_design(name)
    reference = measure(design, study.reference.simulation_settings(), 1)
    if status_of(reference.result) == FAILED:
        raise RuntimeError(f"reference of {name} did not converge: {reference.result.reason}")
    check = simulate(
        design,
        replace(study.reference, nodes_per_cell=study.check_nodes_per_cell).simulation_settings(),
    )
    group = symmetry_group(reference.result.network)
    runs = [
        measure(design, s.simulation_settings(), study.slow_repeats)
        if s.solver == "dynamic" or s.model == "full"
        else measure(design, s.simulation_settings(), study.repeats, warm=True)
        for s, _ in plan
    ]
    return {"reference": reference, "check": check, "runs": runs, "group": group}


def _run_scaling(study: AccuracyStudy) -> list[Measured]:
    target = paper_target(study.scaling_target)
    settings = DEFAULT_SETTING.simulation_settings()
    return [
        measure(
            Design(target, n, initial_genes(target, n)), settings, study.scaling_repeats, warm=True
        )
        for n in study.rods_per_direction
    ]


def study_dataset(
    study: AccuracyStudy,
    plan,
    per_target: dict,
    scaling: list[Measured],
    total_wall_time: float,
    load=(np.nan, np.nan),
) -> xr.Dataset:
    """Dataset over (target, run) and rods: times, errors, status, fronts, choices, cost fit."""
    names = list(per_target)
    shape = (len(names), len(plan))
    num = {k: np.full(shape, np.nan) for k in ("wall", "cpu", "dmax", "drms", "fit", "strain")}
    ints = {
        k: np.zeros(shape, dtype=np.int64)
        for k in ("dofs", "free", "unknowns", "iterations", "steps")
    }
    status, gc7 = np.full(shape, FAILED, dtype=np.int8), np.zeros(shape, dtype=np.int8)
    reason = np.full(shape, "", dtype=object)
    ref_rows = []
    for i, name in enumerate(names):
        data = per_target[name]
        ref = data["reference"].result
        for j, m in enumerate(data["runs"]):
            r = m.result
            status[i, j] = status_of(r)
            num["wall"][i, j], num["cpu"][i, j] = m.wall_time, m.cpu_time
            num["dmax"][i, j], num["drms"][i, j] = shape_errors(r, ref, data["group"])
            if status[i, j] != FAILED:
                num["fit"][i, j] = r.error.fitness
            num["strain"][i, j] = r.max_strain
            ints["dofs"][i, j], ints["free"][i, j] = r.n_dofs, r.n_free
            ints["unknowns"][i, j] = unknowns(r)
            ints["iterations"][i, j], ints["steps"][i, j] = r.iterations, r.steps
            gc7[i, j], reason[i, j] = int(r.gc7_ok), r.reason
        check = data["check"]
        ref_rows.append(
            dict(
                fitness=ref.error.fitness,
                wall=data["reference"].wall_time,
                dofs=ref.n_dofs,
                free=ref.n_free,
                strain=ref.max_strain,
                stable=int(ref.stability.stable),
                gc7=int(ref.gc7_ok),
                units=fitness_units(paper_target(name).kind),
                check_distance=shape_errors(check, ref, data["group"])[0],
                check_fitness=abs(check.error.fitness - ref.error.fitness) / ref.error.fitness
                if status_of(check) != FAILED
                else np.nan,
            )
        )
    ref_fit = np.array([r["fitness"] for r in ref_rows])
    fit_err = np.abs(num["fit"] - ref_fit[:, None])
    rankable = np.array(
        [r["strain"] <= study.strain_limit and r["stable"] and r["gc7"] for r in ref_rows],
        dtype=np.int8,
    )
    tr = ("target", "run")
    data_vars = {
        "status": cf_variable(
            tr,
            status,
            "1",
            "outcome of the run",
            flag_values=np.arange(3, dtype=np.int8),
            flag_meanings=" ".join(STATUSES),
        ),
        "reason": cf_variable(tr, reason.astype(str), "1", "solver status message"),
        "wall_time": cf_variable(
            tr,
            num["wall"],
            "s",
            "median wall-clock time of one forward solve "
            "(network construction included; to failure for failed runs)",
        ),
        "cpu_time": cf_variable(tr, num["cpu"], "s", "median CPU time of one forward solve"),
        "max_distance": cf_variable(
            tr,
            num["dmax"],
            "m",
            "largest node distance to the reference at "
            "equal rest arc length, nearest mirror image (NaN: failed run)",
        ),
        "rms_distance": cf_variable(
            tr,
            num["drms"],
            "m",
            "RMS node distance to the reference at "
            "equal rest arc length, nearest mirror image (NaN: failed run)",
        ),
        "fitness": cf_variable(
            tr,
            num["fit"],
            "mixed: per target, see fitness_units",
            "fitness of eq. (22), R_eq as in the text (NaN: failed run)",
        ),
        "fitness_error": cf_variable(
            tr,
            fit_err,
            "mixed: per target, see fitness_units",
            "|fitness - reference fitness| (NaN: failed run)",
        ),
        "fitness_rel_error": cf_variable(
            tr, fit_err / ref_fit[:, None], "1", "|fitness - reference fitness| / reference fitness"
        ),
        "max_strain": cf_variable(tr, num["strain"], "1", "largest absolute axial strain"),
        "gc7_ok": cf_variable(
            tr,
            gc7,
            "1",
            "all nodes above ground (GC7)",
            flag_values=np.array([0, 1], dtype=np.int8),
            flag_meanings="false true",
        ),
        "dofs": cf_variable(tr, ints["dofs"], "1", "degrees of freedom of the model"),
        "free_dofs": cf_variable(tr, ints["free"], "1", "free (unprescribed) degrees of freedom"),
        "unknowns": cf_variable(
            tr, ints["unknowns"], "1", "unknowns of the Newton system (after symmetry reduction)"
        ),
        "iterations": cf_variable(tr, ints["iterations"], "1", "Newton iterations in all"),
        "steps": cf_variable(tr, ints["steps"], "1", "continuation or time steps"),
        "reference_fitness": cf_variable(
            "target",
            ref_fit,
            "mixed: per target, see fitness_units",
            "fitness of eq. (22) of the reference",
        ),
        "fitness_units": cf_variable(
            "target",
            [r["units"] for r in ref_rows],
            "1",
            "units of the fitness of eq. (22) for the target",
        ),
        "reference_wall_time": cf_variable(
            "target", [r["wall"] for r in ref_rows], "s", "wall-clock time of the reference solve"
        ),
        "reference_free_dofs": cf_variable(
            "target", [r["free"] for r in ref_rows], "1", "free degrees of freedom of the reference"
        ),
        "reference_max_strain": cf_variable(
            "target",
            [r["strain"] for r in ref_rows],
            "1",
            "largest absolute axial strain of the reference",
        ),
        "reference_check_distance": cf_variable(
            "target",
            [r["check_distance"] for r in ref_rows],
            "m",
            "largest node distance between the reference and its check solve (at "
            "check_nodes_per_cell): an estimate of the reference's own error",
        ),
        "reference_check_fitness_rel": cf_variable(
            "target",
            [r["check_fitness"] for r in ref_rows],
            "1",
            "relative fitness difference between the reference and its check solve",
        ),
        "rankable": cf_variable(
            "target",
            rankable,
            "1",
            "reference design admissible to the "
            "optimiser (strain <= strain_limit, stable, GC7): its accuracy "
            "matters for ranking",
            flag_values=np.array([0, 1], dtype=np.int8),
            flag_meanings="false true",
        ),
    }
    coords = _run_coords(plan) | {"target": cf_variable("target", names, "1", "Table 2 design")}
    ds = xr.Dataset(data_vars, coords=coords)
    ds = ds.assign(_scaling_vars(study, scaling))
    ds.attrs = _attrs(study, total_wall_time, load)
    return annotate(ds)


def _run_coords(plan) -> dict:
    settings = [s for s, _ in plan]
    coords = {
        "run": cf_variable("run", np.arange(len(plan)), "1", "setting index"),
        "knob": cf_variable(
            "run", [k for _, k in plan], "1", "sweep the setting belongs to (first one if several)"
        ),
        "label": cf_variable("run", [s.label for s in settings], "1", "setting in words"),
    }
    units = {
        "nodes_per_cell": ("1", "edges per grid cell"),
        "force_rtol": ("1", "Newton force tolerance relative to EI / L^2"),
        "first_step": ("1", "first continuation step in the actuation parameter"),
        "growth": ("1", "continuation step growth factor"),
        "dt": ("s", "dynamic time step"),
        "solver": ("1", "solver"),
        "model": ("1", "rod model"),
        "joint": ("1", "joint method at the crossings"),
    }
    for f in fields(Setting):
        unit, long_name = units[f.name]
        coords[f.name] = cf_variable("run", [getattr(s, f.name) for s in settings], unit, long_name)
    return coords


def _scaling_vars(study: AccuracyStudy, scaling: list[Measured]) -> dict:
    n = list(study.rods_per_direction)
    rods = [2 * k for k in n]
    wall = np.array([m.wall_time for m in scaling])
    cpu = np.array([m.cpu_time for m in scaling])
    free = np.array([m.result.n_free for m in scaling])
    ok = np.array([status_of(m.result) != FAILED for m in scaling])
    p_dofs, c_dofs = fit_power_law(free[ok], wall[ok])
    p_rods, c_rods = fit_power_law(np.array(rods)[ok], wall[ok])
    p_cpu, _ = fit_power_law(free[ok], cpu[ok])
    return {
        "scaling_wall_time": cf_variable(
            "rods", wall, "s", "median wall-clock time of one forward solve, default static setting"
        ),
        "scaling_cpu_time": cf_variable("rods", cpu, "s", "median CPU time of one forward solve"),
        "scaling_dofs": cf_variable(
            "rods", [m.result.n_dofs for m in scaling], "1", "degrees of freedom of the model"
        ),
        "scaling_free_dofs": cf_variable("rods", free, "1", "free degrees of freedom"),
        "scaling_unknowns": cf_variable(
            "rods",
            [unknowns(m.result) for m in scaling],
            "1",
            "unknowns of the Newton system (after symmetry reduction)",
        ),
        "scaling_status": cf_variable(
            "rods",
            [status_of(m.result) for m in scaling],
            "1",
            "outcome of the run",
            flag_values=np.arange(3, dtype=np.int8),
            flag_meanings=" ".join(STATUSES),
        ),
        "scaling_reason": cf_variable(
            "rods", [m.result.reason for m in scaling], "1", "solver status message"
        ),
        "scaling_fitness": cf_variable(
            "rods",
            [m.result.error.fitness for m in scaling],
            fitness_units(paper_target(study.scaling_target).kind),
            "fitness of eq. (22)",
        ),
        "exponent_time_vs_dofs": cf_variable(
            (),
            p_dofs,
            "1",
            "p in wall time = c * free_dofs^p (least squares on logs, converged runs)",
        ),
        "prefactor_time_vs_dofs": cf_variable((), c_dofs, "s", "c in wall time = c * free_dofs^p"),
        "exponent_time_vs_rods": cf_variable((), p_rods, "1", "p in wall time = c * rods^p"),
        "prefactor_time_vs_rods": cf_variable((), c_rods, "s", "c in wall time = c * rods^p"),
        "exponent_cpu_time_vs_dofs": cf_variable((), p_cpu, "1", "p in CPU time = c * free_dofs^p"),
        "rods": cf_variable("rods", rods, "1", "total rod count (both directions)"),
        "rods_per_direction": cf_variable("rods", n, "1", "rods per direction"),
    }


def annotate(ds: xr.Dataset) -> xr.Dataset:
    """(Re)compute the Pareto fronts and the chosen defaults from the dataset's values and its
    thresholds (attributes): ``on_front`` (time vs max node distance), ``on_front_fitness``
    (time vs relative fitness error), ``chosen_run_per_target`` and ``chosen_run`` (-1: none)."""
    ok = (ds.status == OK).values
    resolution = float(ds.attrs.get("front_resolution", 0.0))
    fronts = {
        key: np.stack(
            [
                pareto_front(ds.wall_time.values[i], ds[var].values[i], ok[i], resolution)
                for i in range(ds.sizes["target"])
            ]
        ).astype(np.int8)
        for key, var in (("d", "max_distance"), ("f", "fitness_rel_error"))
    }
    flag = dict(flag_values=np.array([0, 1], dtype=np.int8), flag_meanings="false true")
    per_target = [choose_default(ds, targets=[t]) for t in ds.target.values]
    overall = choose_default(ds)
    ds = ds.assign(
        on_front=cf_variable(
            ("target", "run"),
            fronts["d"],
            "1",
            "on the Pareto front of wall time vs max node distance (ok runs, errors "
            "within front_resolution count as equal)",
            **flag,
        ),
        on_front_fitness=cf_variable(
            ("target", "run"),
            fronts["f"],
            "1",
            "on the Pareto front of wall time vs relative fitness error (ok runs)",
            **flag,
        ),
        chosen_run_per_target=cf_variable(
            "target",
            [-1 if c is None else c for c in per_target],
            "1",
            "cheapest run within both thresholds on this target (-1: none)",
        ),
        chosen_run=cf_variable(
            (),
            -1 if overall is None else overall,
            "1",
            "cheapest run within both thresholds on every rankable target (-1: none)",
        ),
        default_run=cf_variable((), _default_index(ds), "1", "run of the current library default"),
    )
    ds.attrs["chosen_default"] = "none" if overall is None else str(ds.label.values[overall])
    return ds


def _default_index(ds: xr.Dataset) -> int:
    hits = np.flatnonzero(ds.knob.values == "default")
    return int(hits[0]) if len(hits) else -1


def _attrs(study: AccuracyStudy, total_wall_time: float, load) -> dict:
    return {
        "Conventions": "CF-1.8",
        "title": "gridshell accuracy study: wall time against shape and fitness error of one "
        "forward solve, Table 2 designs",
        "history": f"{datetime.now(UTC).isoformat(timespec='seconds')} gridshell study accuracy",
        "source": f"gridshell {gridshell.__version__}",
        "study": to_json(asdict(study)),
        "default_setting": DEFAULT_SETTING.label,
        "reference_setting": study.reference.label,
        "max_distance_m": study.max_distance,
        "fitness_rtol": study.fitness_rtol,
        "strain_limit": study.strain_limit,
        "front_resolution": study.front_resolution,
        "threshold_reason": (
            f"max node distance <= {study.max_distance * 1e3:g} mm: a fabrication tolerance, "
            "well below the 2-13 mm node-to-target distances of good designs. Relative fitness "
            f"error <= {study.fitness_rtol:g}: well below the differences (10 % and more) "
            "between the designs the optimiser ranks; the fitness error is mostly the sampling "
            "bias of the node mean in eq. (22), which differs from design to design, so it does "
            "not cancel when designs are compared. Both on every rankable target (reference "
            f"strain <= {study.strain_limit:g}, stable, GC7): a design beyond the strain limit "
            "gets an infinite fitness whatever the solve's accuracy."
        ),
        "timing": "median of repeated simulate() calls after a numba warm-up, one process, "
        "time.perf_counter (wall) and time.process_time (CPU)",
        "total_wall_time_s": float(total_wall_time),
        "load_average_1min_start_end": json.dumps([float(x) for x in load]),
        "cpu_count": os.cpu_count() or 0,
    }


# --- tables -------------------------------------------------------------------------------


def run_table(ds: xr.Dataset, target: str) -> pd.DataFrame:
    """Every run of one target: setting, status, times, errors, front and choice flags."""
    t = ds.sel(target=target)
    chosen = int(t.chosen_run_per_target)
    return pd.DataFrame(
        {
            "target": target,
            "setting": t.label.values,
            "knob": t.knob.values,
            "status": [STATUSES[int(s)] for s in t.status.values],
            "wall [ms]": 1e3 * t.wall_time.values,
            "CPU [ms]": 1e3 * t.cpu_time.values,
            "free DOFs": t.free_dofs.values,
            "max dist [mm]": 1e3 * t.max_distance.values,
            "RMS dist [mm]": 1e3 * t.rms_distance.values,
            "fitness err [%]": 1e2 * t.fitness_rel_error.values,
            "front": t.on_front.values.astype(bool),
            "chosen (target)": ds.run.values == chosen,
            "chosen (all)": ds.run.values == int(ds.chosen_run),
            "default": ds.run.values == int(ds.default_run),
        }
    )


def pareto_table(ds: xr.Dataset) -> pd.DataFrame:
    """Per target, the points on the front of wall time vs max node distance plus the current
    default and the chosen settings, cheapest first. Failed runs never appear."""
    parts = []
    for target in ds.target.values:
        table = run_table(ds, str(target))
        keep = table.front | table["chosen (target)"] | table["chosen (all)"] | table.default
        parts.append(table[keep & (table.status != "failed")].sort_values("wall [ms]"))
    return pd.concat(parts, ignore_index=True)


def chosen_table(ds: xr.Dataset) -> pd.DataFrame:
    """Per target: the current default, the cheapest setting within the thresholds on that
    target and the overall choice, with measured time and errors."""
    rows = []
    for target in ds.target.values:
        table = run_table(ds, str(target))
        picks = [
            ("default", int(ds.default_run)),
            ("chosen for this target", int(ds.chosen_run_per_target.sel(target=target))),
            ("chosen for all rankable targets", int(ds.chosen_run)),
        ]
        for what, run in picks:
            row = {
                "target": str(target),
                "which": what,
                "rankable": bool(ds.rankable.sel(target=target)),
            }
            if run < 0:
                row["setting"] = "none within the thresholds"
            else:
                row |= (
                    table.iloc[run]
                    .drop(["target", "front", "chosen (target)", "chosen (all)", "default"])
                    .to_dict()
                )
            rows.append(row)
    return pd.DataFrame(rows)


# --- figures ------------------------------------------------------------------------------


def plot_accuracy_study(ds: xr.Dataset) -> Figure:
    """Per target (columns): wall time against max node distance (top) and relative fitness
    error (bottom), log-log; colour = knob, front as a step line, thresholds dashed, default
    ringed, chosen starred, unstable hollow, failed as red x at the top."""
    names = [str(t) for t in ds.target.values]
    fig = Figure(figsize=(3.6 * len(names) + 2.2, 6.4), layout="constrained")
    axes = fig.subplots(2, len(names), squeeze=False)
    rows = (
        (
            "max_distance",
            "on_front",
            1e3,
            "max node distance [mm]",
            1e3 * float(ds.attrs["max_distance_m"]),
        ),
        (
            "fitness_rel_error",
            "on_front_fitness",
            1e2,
            "fitness error [%]",
            1e2 * float(ds.attrs["fitness_rtol"]),
        ),
    )
    for col, name in enumerate(names):
        t = ds.sel(target=name)
        for row, (var, front, scale, ylabel, threshold) in enumerate(rows):
            _plot_panel(
                axes[row, col],
                t,
                var,
                front,
                scale,
                threshold,
                int(ds.default_run),
                int(t.chosen_run_per_target),
                int(ds.chosen_run),
            )
            axes[row, col].set_ylabel(ylabel if col == 0 else "")
            axes[row, col].set_xlabel("wall time per solve [s]" if row == 1 else "")
        rank = "" if int(t.rankable) else " (not rankable)"
        axes[0, col].set_title(f"{name}{rank}", fontsize=10)
    used = [k for k in KNOBS if k in set(ds.knob.values)]
    handles = [
        Line2D([], [], color=KNOB_COLOURS[k], marker="o", linestyle="none", label=KNOB_LABELS[k])
        for k in used
    ]
    handles += [
        Line2D([], [], color="black", linestyle="-", drawstyle="steps-post", label="Pareto front"),
        Line2D(
            [],
            [],
            color="black",
            marker="o",
            markerfacecolor="none",
            markersize=12,
            linestyle="none",
            label="current default",
        ),
        Line2D(
            [],
            [],
            color="gold",
            marker="*",
            markeredgecolor="black",
            markersize=12,
            linestyle="none",
            label="chosen (this target)",
        ),
        Line2D(
            [],
            [],
            color="red",
            marker="D",
            markerfacecolor="none",
            markersize=10,
            linestyle="none",
            label="chosen (all rankable)",
        ),
        Line2D(
            [],
            [],
            color="0.3",
            marker="o",
            markerfacecolor="none",
            linestyle="none",
            label="unstable",
        ),
        Line2D([], [], color="red", marker="x", linestyle="none", label="failed"),
        Line2D([], [], color="0.4", linestyle="--", label="threshold"),
    ]
    fig.legend(handles=handles, loc="outside right upper", fontsize=8)
    return fig


def _plot_panel(
    ax,
    t: xr.Dataset,
    var: str,
    front: str,
    scale: float,
    threshold: float,
    default: int,
    chosen: int,
    overall: int,
) -> None:
    status, wall = t.status.values, t.wall_time.values
    error = scale * t[var].values
    floor = _floor(error)
    shown = np.where(np.isfinite(error), np.maximum(error, floor), np.nan)
    for knob in KNOBS:
        for code, face in ((OK, None), (UNSTABLE, "none")):
            pick = (t.knob.values == knob) & (status == code) & np.isfinite(shown)
            if pick.any():
                colour = KNOB_COLOURS[knob]
                ax.scatter(
                    wall[pick],
                    shown[pick],
                    s=18,
                    zorder=3,
                    edgecolors=colour,
                    facecolors=colour if face is None else face,
                )
    on = t[front].values.astype(bool)
    if on.any():
        order = np.argsort(wall[on])
        ax.plot(
            wall[on][order],
            shown[on][order],
            color="black",
            lw=0.8,
            drawstyle="steps-post",
            zorder=2,
        )
    for index, style in (
        (default, dict(marker="o", markerfacecolor="none", markersize=12, color="black")),
        (chosen, dict(marker="*", color="gold", markeredgecolor="black", markersize=13)),
        (overall, dict(marker="D", markerfacecolor="none", color="red", markersize=10)),
    ):
        if index >= 0 and np.isfinite(shown[index]):
            ax.plot(wall[index], shown[index], linestyle="none", zorder=4, **style)
    failed = status == FAILED
    if failed.any():
        ax.plot(
            wall[failed],
            np.full(failed.sum(), 0.92),
            "x",
            color="red",
            transform=ax.get_xaxis_transform(),
            zorder=4,
        )
    ax.axhline(threshold, color="0.4", linestyle="--", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.grid(True, which="major", alpha=0.3)


def _floor(values: np.ndarray) -> float:
    """Smallest value shown on a log axis: errors below (or at zero) are drawn there."""
    positive = values[np.isfinite(values) & (values > 0)]
    return float(positive.min()) if positive.size else 1e-6


def plot_cost(ds: xr.Dataset) -> Figure:
    """Wall time of the default static solve against free DOFs and against rods, log-log, with
    the fitted power laws."""
    fig = Figure(figsize=(8.5, 3.6), layout="constrained")
    axes = fig.subplots(1, 2)
    wall = ds.scaling_wall_time.values
    for ax, x, key, xlabel in (
        (axes[0], ds.scaling_free_dofs.values, "dofs", "free DOFs"),
        (axes[1], ds.rods.values, "rods", "rods"),
    ):
        ok = ds.scaling_status.values != FAILED
        left = np.array(["leaving an unstable" in r for r in ds.scaling_reason.values])
        ax.loglog(x[ok & ~left], wall[ok & ~left], "o", color="#4c72b0", label="solved")
        if (ok & left).any():
            ax.loglog(
                x[ok & left],
                wall[ok & left],
                "s",
                color="#dd8452",
                label="solved, first equilibrium unstable, left it",
            )
        if (~ok).any():
            ax.loglog(x[~ok], wall[~ok], "x", color="red", label="failed (time to failure)")
        p, c = float(ds[f"exponent_time_vs_{key}"]), float(ds[f"prefactor_time_vs_{key}"])
        if np.isfinite(p):
            xs = np.geomspace(x.min(), x.max(), 50)
            ax.loglog(xs, c * xs**p, "--", color="0.3", label=f"fit: time ∝ {xlabel}^{p:.2f}")
        ax.legend(fontsize=7)
        ax.set_xlabel(xlabel)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("wall time per solve [s]")
    study = json.loads(ds.attrs["study"])
    fig.suptitle(
        f"cost of the default static solve, {study['scaling_target']} (area-based initial designs)",
        fontsize=10,
    )
    return fig


def write_accuracy_study(ds: xr.Dataset, out_dir) -> list[Path]:
    """Write ``accuracy.nc`` (atomically), the figures ``accuracy.{png,pdf}`` and
    ``accuracy_cost.{png,pdf}``, and the tables ``accuracy_pareto.{csv,md}`` (Pareto points,
    default and chosen settings) and ``accuracy_chosen.{csv,md}`` into ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [write_dataset(ds, out_dir / "accuracy.nc")]
    for stem, fig in (("accuracy", plot_accuracy_study(ds)), ("accuracy_cost", plot_cost(ds))):
        paths += save_figure(fig, [out_dir / f"{stem}.png", out_dir / f"{stem}.pdf"])
    for stem, table in (
        ("accuracy_pareto", pareto_table(ds)),
        ("accuracy_chosen", chosen_table(ds)),
    ):
        write_table(table, out_dir / f"{stem}.csv", out_dir / f"{stem}.md")
        paths += [out_dir / f"{stem}.csv", out_dir / f"{stem}.md"]
    return paths

"""Cost and accuracy of the static forward solve per resolution, plain and nested (for
``benchmarks/forward.py``).

Counts and times of the Hessian assemblies and factorisations come from wrapping the library's
functions for the duration of one instrumented solve (:class:`Instrumented`); the medians come
from separate, uninstrumented repeats, taken in rounds over the solves of one table
(:func:`interleaved`). Times are per solve on one core after a JIT warm-up: wall
(``time.perf_counter``) and CPU (``time.process_time``).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pandas as pd

import gridshell as gs
from gridshell.mechanics.centreline import CentrelineModel
from gridshell.mechanics.full import FullModel
from gridshell.simulation.comparison import node_distances
from gridshell.solvers import linalg
from gridshell.solvers.assembly import DofAssembler
from gridshell.solvers.banded import BandCholesky
from gridshell.studies.accuracy.analysis import fit_power_law

PAPER = ("hemisphere", "paraboloid", "gaussian", "semi-ellipsoid")
RESOLUTIONS = (4, 8, 16, 32)
REFERENCE = 48
SCALING_N = (5, 7, 9, 11, 13)
#: Nested solves per fine resolution: coarse edges per cell.
NESTED = {4: (2,), 8: (4,), 16: (4,), 32: (4, 2)}


class Instrumented:
    """Context manager counting and timing Hessian assemblies (element Hessians and their
    scatter into the system matrix) and factorisations (Cholesky, pivoted LU, negative-curvature
    direction, lowest mode; with their triangular solves) by wrapping the library's functions;
    restores them on exit. Nested calls of one category count and time once (the outermost)."""

    def __init__(self):
        self.count = {"assembly": 0, "factorisation": 0}
        self.seconds = {"assembly": 0.0, "factorisation": 0.0}
        self._depth = {"assembly": 0, "factorisation": 0}
        self._undo: list[Callable[[], None]] = []

    def _wrap(self, function, category: str, counted: bool, when=None):
        def wrapped(*args, **kwargs):
            if self._depth[category] or (when is not None and not when(*args, **kwargs)):
                return function(*args, **kwargs)
            self._depth[category] += 1
            start = time.perf_counter()
            try:
                return function(*args, **kwargs)
            finally:
                self.seconds[category] += time.perf_counter() - start
                self._depth[category] -= 1
                self.count[category] += counted

        return wrapped

    def _patch_function(self, function, category: str, counted: bool = True):
        """Replace ``function`` wherever a gridshell module imported it by name."""
        wrapped = self._wrap(function, category, counted)
        for module in list(sys.modules.values()):
            if getattr(module, "__name__", "").startswith("gridshell"):
                for name, value in list(vars(module).items()):
                    if value is function:
                        setattr(module, name, wrapped)
                        self._undo.append(lambda m=module, n=name, v=value: setattr(m, n, v))

    def _patch_method(self, cls, name: str, category: str, counted: bool, when=None):
        original = cls.__dict__[name]
        setattr(cls, name, self._wrap(original, category, counted, when))
        self._undo.append(lambda: setattr(cls, name, original))

    def __enter__(self):
        for function in (
            linalg.factor_symmetric,
            linalg.solve_pivoted,
            linalg.negative_curvature_direction,
            linalg.lowest_mode,
        ):
            self._patch_function(function, "factorisation")
        for cls in (BandCholesky, linalg._DenseCholesky):
            self._patch_method(cls, "solve", "factorisation", counted=False)
        for name in ("hessian", "system"):
            self._patch_method(DofAssembler, name, "assembly", counted=True)
        for cls, name in (
            (CentrelineModel, "evaluate"),
            (CentrelineModel, "solver_evaluate"),  # one element per mirror orbit
            (FullModel, "evaluate"),
        ):
            self._patch_method(
                cls, name, "assembly", False, lambda _, q, want_hessian=True: want_hessian
            )
        return self

    def __exit__(self, *exc):
        for undo in reversed(self._undo):
            undo()
        self._undo.clear()


def timed(design, settings, coarse=None):
    """(result, wall s, CPU s) of one solve."""
    wall, cpu = time.perf_counter(), time.process_time()
    result = gs.simulate(design, settings, coarse=coarse)
    return result, time.perf_counter() - wall, time.process_time() - cpu


def warm_up() -> None:
    """Compile the JIT kernels and fill the caches (plain and nested)."""
    design = gs.paper_design("hemisphere")
    gs.simulate(design, gs.SimulationSettings(nodes_per_cell=4))
    gs.simulate(design, gs.SimulationSettings(nodes_per_cell=4, coarse_nodes_per_cell=2))


def gaussian_initial(n: int) -> gs.Design:
    target = gs.paper_target("gaussian")
    return gs.Design(target, n, gs.initial_genes(target, n))


def designs() -> dict[str, gs.Design]:
    out = {name: gs.paper_design(name) for name in PAPER}
    out["gaussian initial (26 rods)"] = gaussian_initial(13)
    return out


def reference(design) -> tuple[gs.SimulationResult, str]:
    """The fine reference: plain at REFERENCE edges per cell, force_rtol 1e-10; nested from 4
    where the plain solve does not converge."""
    settings = gs.SimulationSettings(nodes_per_cell=REFERENCE, force_rtol=1e-10)
    result = gs.simulate(design, settings)
    if result.converged:
        return result, "plain"
    result = gs.simulate(design, replace(settings, coarse_nodes_per_cell=4))
    return result, "nested from 4"


def interleaved(cases: list, repeats: int) -> list[list[tuple]]:
    """``repeats`` timed solves (:func:`timed`) of each (design, settings) case, taken in
    rounds (every case once per round), so that a slow spell of a shared machine falls on all
    cases alike instead of on the few consecutive repeats of one; per case its runs."""
    runs: list[list[tuple]] = [[] for _ in cases]
    for _ in range(repeats):
        for own, (design, settings) in zip(runs, cases, strict=True):
            own.append(timed(design, settings))
    return runs


def measure(design, settings, runs: list[tuple]) -> dict:
    """Median wall and CPU time of the timed ``runs`` of one case, and one instrumented
    solve's counts and time split."""
    with Instrumented() as probe:
        result, wall, _ = timed(design, settings)
    assembly, factor = probe.seconds["assembly"], probe.seconds["factorisation"]
    return dict(
        result=result,
        median_ms=1e3 * np.median([r[1] for r in runs]),
        median_cpu_ms=1e3 * np.median([r[2] for r in runs]),
        newton_iterations=result.iterations,
        coarse_iterations=result.coarse.iterations if result.coarse is not None else 0,
        factorisations=probe.count["factorisation"],
        assemblies=probe.count["assembly"],
        assembly_pct=100 * assembly / wall,
        factorisation_pct=100 * factor / wall,
        rest_pct=100 * (wall - assembly - factor) / wall,
    )


def solve_name(coarse: int | None) -> str:
    return "plain" if coarse is None else f"nested from {coarse}"


def resolution_table(repeats: int) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per design, resolution and solve: cost, counts, split and error against the
    reference; and the references."""
    rows, references = [], []
    for name, design in designs().items():
        ref, how = reference(design)
        references.append(
            dict(
                design=name,
                rods=2 * design.n,
                reference=f"{how} at {REFERENCE} edges per cell, force_rtol 1e-10",
                converged=ref.converged,
                stable=ref.stability.stable,
                fitness=ref.fit.fitness,
            )
        )
        solves = [(k, coarse) for k in RESOLUTIONS for coarse in (None, *NESTED[k])]
        settings_of = [
            gs.SimulationSettings(nodes_per_cell=k, coarse_nodes_per_cell=coarse)
            for k, coarse in solves
        ]
        runs = interleaved([(design, settings) for settings in settings_of], repeats)
        for (k, coarse), settings, own in zip(solves, settings_of, runs, strict=True):
            m = measure(design, settings, own)
            result = m.pop("result")
            error = node_distances(result.network, result.positions, ref.network, ref.positions)
            rows.append(
                dict(
                    design=name,
                    edges_per_cell=k,
                    solve=solve_name(coarse),
                    free_dofs=result.n_free,
                    converged=result.converged,
                    stable=result.stability.stable,
                    **m,
                    max_error_mm=1e3 * error.max(),
                    fitness_error=abs(result.fit.fitness - ref.fit.fitness),
                )
            )
            print(
                f"{name:28s} K={k:2d} {solve_name(coarse):14s} "
                f"{rows[-1]['median_ms']:9.1f} ms, error {rows[-1]['max_error_mm']:.3f} mm, "
                f"converged {result.converged}",
                flush=True,
            )
    return pd.DataFrame(rows), pd.DataFrame(references)


def scaling_tables(repeats: int) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Solve time at 32 edges per cell over the Gaussian initial designs (points) and the
    fitted exponents against free DOFs and rod count."""
    k = RESOLUTIONS[-1]
    cases = [
        (
            n,
            coarse,
            gaussian_initial(n),
            gs.SimulationSettings(nodes_per_cell=k, coarse_nodes_per_cell=coarse),
        )
        for n in SCALING_N
        for coarse in (None, *NESTED[k])
    ]
    timings = interleaved([(design, settings) for _, _, design, settings in cases], repeats)
    points = []
    for (n, coarse, _, _), runs in zip(cases, timings, strict=True):
        result = runs[-1][0]
        points.append(
            dict(
                rods=2 * n,
                solve=solve_name(coarse),
                free_dofs=result.n_free,
                converged=result.converged,
                newton_iterations=result.iterations,
                median_ms=1e3 * np.median([r[1] for r in runs]),
                median_cpu_ms=1e3 * np.median([r[2] for r in runs]),
            )
        )
        print(f"scaling: {2 * n} rods {solve_name(coarse)}: {points[-1]['median_ms']:.1f} ms")
    points = pd.DataFrame(points)
    exponents = []
    for solve, group in points.groupby("solve", sort=False):
        exponents.append(
            dict(
                solve=solve,
                rods=f"{group.rods.min()}-{group.rods.max()}",
                all_converged=bool(group.converged.all()),
                cpu_vs_free_dofs=fit_power_law(group.free_dofs, group.median_cpu_ms)[0],
                cpu_vs_rods=fit_power_law(group.rods, group.median_cpu_ms)[0],
                wall_vs_free_dofs=fit_power_law(group.free_dofs, group.median_ms)[0],
                wall_vs_rods=fit_power_law(group.rods, group.median_ms)[0],
            )
        )
    return points, pd.DataFrame(exponents)

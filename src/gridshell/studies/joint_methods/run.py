"""The joint-method study from plan to dataset."""

from __future__ import annotations

import time

import xarray as xr

from gridshell.studies.joint_methods.dataset import study_dataset
from gridshell.studies.joint_methods.measure import simulate_all
from gridshell.studies.joint_methods.scene import SolverStudy, planned_runs


def run_solver_study(study: SolverStudy | None = None) -> xr.Dataset:
    """Run the Fig. 9 grid and return its dataset (see :func:`study_dataset`).

    With ``workers > 1`` the runs go to spawned processes, so a script calling this must do so
    under ``if __name__ == "__main__":``."""
    study = study or SolverStudy()
    start = time.perf_counter()
    references, runs = planned_runs(study)
    measured = simulate_all(references + runs, study)
    reference_measured = measured[: len(references)]
    reference_results = {
        run.discretisation: m for run, m in zip(references, reference_measured, strict=True)
    }
    for run, ref in zip(references, reference_measured, strict=True):
        if not ref.result.converged:
            raise RuntimeError(
                f"reference run ({run.discretisation}, dt={run.dt:g} s) did not "
                f"converge: {ref.result.reason}"
            )
    return study_dataset(
        study, runs, measured[len(references) :], reference_results, time.perf_counter() - start
    )

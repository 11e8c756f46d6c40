"""Speed against accuracy of one forward solve, and its cost against the rod count.

For each of the four Table 2 designs (:func:`gridshell.design.design.paper_design`) the knobs
that trade speed for accuracy are swept one at a time around the library default
(:data:`DEFAULT_SETTING`: static solver, centreline model, shared-node joints): edges per grid
cell, Newton force tolerance, the static continuation (first step, growth), the joint
method, the model and the dynamic solver with its time step; plus a ``nodes_per_cell`` x
``force_rtol`` grid for the static solver. Every run is timed and compared with a fine, tightly
converged static reference (node distance in m, fitness error of eq. (22)); the cheapest
setting within the study's thresholds on every rankable target is the chosen default. A cost
study times the default static setting on the area-based initial designs of one target for
several rod counts and fits power laws of time against free DOFs and against rods.

Modules
-------
plan
    The knobs, :class:`Setting`, :class:`AccuracyStudy` and the list of runs.
measure
    Timed solves (:func:`gridshell.studies.accuracy.measure.measure`, imported from the module
    since it shares the module's name), warm-up, status and shape errors of a run; the runs of
    one target and of the cost study.
analysis
    Power-law fit, Pareto fronts, the chosen default and the tables.
dataset
    The netCDF dataset of all runs.
run
    :func:`run_accuracy_study`, the whole study.

The figures and the files written are in :mod:`gridshell.reporting.accuracy_plots`.
"""

from gridshell.studies.accuracy.analysis import (
    FITNESS_ERRORS,
    annotate,
    choose_default,
    chosen_table,
    fit_power_law,
    pareto_front,
    pareto_table,
    run_table,
)
from gridshell.studies.accuracy.dataset import study_dataset
from gridshell.studies.accuracy.measure import (
    BOOLEAN_FLAGS,
    FAILED,
    OK,
    STATUS_FLAGS,
    STATUSES,
    UNSTABLE,
    Measured,
    TargetRuns,
    measure_scaling,
    measure_target,
    shape_errors,
    status_of,
    unknowns,
    warm_up,
)
from gridshell.studies.accuracy.plan import (
    DEFAULT_SETTING,
    KNOB_LABELS,
    KNOBS,
    AccuracyStudy,
    Setting,
    planned_settings,
)
from gridshell.studies.accuracy.run import run_accuracy_study

__all__ = [
    "BOOLEAN_FLAGS",
    "DEFAULT_SETTING",
    "FAILED",
    "FITNESS_ERRORS",
    "KNOBS",
    "KNOB_LABELS",
    "OK",
    "STATUSES",
    "STATUS_FLAGS",
    "UNSTABLE",
    "AccuracyStudy",
    "Measured",
    "Setting",
    "TargetRuns",
    "annotate",
    "choose_default",
    "chosen_table",
    "fit_power_law",
    "measure_scaling",
    "measure_target",
    "pareto_front",
    "pareto_table",
    "planned_settings",
    "run_accuracy_study",
    "run_table",
    "shape_errors",
    "status_of",
    "study_dataset",
    "unknowns",
    "warm_up",
]

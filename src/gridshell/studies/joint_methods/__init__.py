"""Paper Fig. 9 (section 5.1): which joint method reaches the right shell, and how fast.

Scene: a flat circular gridshell of radius 0.5 m with 5 + 5 equally spaced rods (E = 1 GPa,
r = 1 cm, the default :class:`~gridshell.mechanics.section.Section`) whose ends move at 0.01 m/s
onto a circle of radius 0.4 m (actuation 0.1 m / 0.01 m/s = 10 s), run for 12 s with the dynamic
solver at a FIXED time step (``max_dt_cuts=0``: a failing step is a failure). The grid is
joint method x k_s (multiples of EI) x dt x discretisation. The shared-node (mapping) method
has no spring: it runs once per (dt, discretisation) and its result is repeated along k_s.

Every run is compared with a reference at the same discretisation: the shared-node dynamic
solve at the largest time step of the study, with step halving allowed and a force tolerance
100 times tighter. It ends with the relaxation to a static equilibrium, so the time step only
decides which branch is followed, not the accuracy of the end state. Outcomes:

- *correct*: converged, and the largest node distance (per rod, at equal rest arc length,
  :func:`gridshell.simulation.comparison.node_distances`) to the reference or to one of its mirror
  images is at most ``tolerance`` (1 mm);
- *wrong*: converged farther away;
- *failed*: no convergence, blow-up (explicit springs) or a non-finite state.

Mirror images count because the scene has the 8 symmetries of the square grid and the
perfectly flat, symmetric grid buckles into one of several equivalent twins, picked by
round-off (the node order differs between a spring network and a shared-node one).

Modules: :mod:`.scene` (the scene and the runs), :mod:`.measure` (running and classifying),
:mod:`.dataset` (dataset and table), :mod:`.run` (:func:`run_solver_study`). The figure and the
files written are in :mod:`gridshell.reporting.joint_method_plots`.
"""

from gridshell.studies.joint_methods.dataset import study_dataset, study_table
from gridshell.studies.joint_methods.measure import (
    CORRECT,
    FAILED,
    OUTCOMES,
    WRONG,
    Measured,
    classify,
    shape_distance,
    simulate_all,
    simulate_run,
    warm_up,
)
from gridshell.studies.joint_methods.run import run_solver_study
from gridshell.studies.joint_methods.scene import (
    BOUNDARY_RADIUS,
    FOOTPRINT_RADIUS,
    METHOD_LABELS,
    METHODS,
    PAPER,
    RODS_PER_DIRECTION,
    Run,
    SolverStudy,
    planned_runs,
    run_settings,
    scene_layout,
    scene_network,
)

__all__ = [
    "BOUNDARY_RADIUS",
    "CORRECT",
    "FAILED",
    "FOOTPRINT_RADIUS",
    "METHODS",
    "METHOD_LABELS",
    "OUTCOMES",
    "PAPER",
    "RODS_PER_DIRECTION",
    "WRONG",
    "Measured",
    "Run",
    "SolverStudy",
    "classify",
    "planned_runs",
    "run_settings",
    "run_solver_study",
    "scene_layout",
    "scene_network",
    "shape_distance",
    "simulate_all",
    "simulate_run",
    "study_dataset",
    "study_table",
    "warm_up",
]

"""Studies that reproduce or extend the paper's measurements (each one library function plus a
``gridshell study <name>`` command); their figures are in :mod:`gridshell.reporting`.

Modules
-------
joint_methods
    Paper Fig. 9 (``gridshell study solvers``): joint methods (explicit spring, implicit
    spring, shared node) against spring stiffness, time step and discretisation. Figure:
    :mod:`gridshell.reporting.joint_method_plots`.
accuracy
    Speed against error of one forward solve on the Table 2 designs (Pareto fronts, the
    cheapest setting within the error thresholds) and the cost against the rod count; a
    subpackage (plan, measure, analysis, dataset, run). Figures:
    :mod:`gridshell.reporting.accuracy_plots`.
"""

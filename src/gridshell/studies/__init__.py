"""Studies that reproduce or extend the paper's measurements (each one library function plus a
``gridshell study <name>`` command).

Modules
-------
solvers
    Paper Fig. 9: joint methods (explicit spring, implicit spring, shared node) against spring
    stiffness, time step and discretisation.
accuracy
    Speed against error of one forward solve on the Table 2 designs (Pareto fronts, the
    cheapest setting within the error thresholds) and the cost against the rod count.
"""

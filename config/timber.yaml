# Timber laths on the hemisphere and the Gaussian, designed so that no lath is stressed beyond
# its design strength (utilisation <= 1). The rod is the timber-lath preset: strength class
# C40 (EN 338), 0.6 x 0.5 mm, bent about its weak axis, design strengths by EN 1995-1-1
# (gridshell.mechanics.presets); the rectangular section is simulated with the full model.
# Self-contained, so it gives the same study whether or not it is merged over
# config/config.yaml:
#   snakemake -c2 --configfile config/timber.yaml
# The search starts from the paper's Table 2 design (its optimum for the paper's rod) and runs
# CMA-ES with 300 evaluations, five times the 60 that fitted the study's time before the full
# model had its mirror-symmetry reduction (which solves perturbed timber designs at 4 edges per
# cell about 5x faster in CPU time, benchmarks/full_symmetry.py for the Table 2 designs); the
# final design is the better of its two best at the reference, 8 edges per cell.
targets:
  hemisphere-lath:
    surface: {kind: hemisphere}
    rods: [10]
    search: {start: paper}
  gaussian-lath:
    surface: {kind: gaussian}
    rods: [10]
    search: {start: paper}
run_targets: [hemisphere-lath, gaussian-lath]
optimizers: [cmaes]
seeds: [0]
search:
  threads: 2
  fitness:
    rod: {preset: timber-lath}
    utilisation_limit: 1.0
    max_total_iterations: 2000   # thin laths in the full model need more Newton iterations
  cmaes: {max_evaluations: 300, restarts: 0}
  certification: {candidates: 2, max_iterations: 0}   # the full model has no sensitivities
reference:
  nodes_per_cell: 8
  snapshots: [0.0, 0.2, 1.0]
  eigenvalue: false
  max_total_iterations: 2000
studies: {solvers: none, accuracy: none}

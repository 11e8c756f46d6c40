# Timber laths on the hemisphere and the Gaussian, designed so that no lath is stressed beyond
# its design strength (utilisation <= 1). The rod is the timber-lath preset: strength class
# C40 (EN 338), 0.6 x 0.5 mm, bent about its weak axis, design strengths by EN 1995-1-1
# (gridshell.mechanics.presets); the rectangular section is simulated with the full model.
# Self-contained, so it gives the same study whether or not it is merged over
# config/config.yaml:
#   snakemake -c2 --configfile config/timber.yaml
# Each lath search runs CMA-ES with 300 evaluations (five times the 60 that fitted the study's
# time before the full model had its mirror-symmetry reduction) from a design for the paper's
# round rod of the same surface: the hemisphere from the paper's Table 2 design; the Gaussian,
# whose Table 2 design keeps a rod loop with laths, from the final design of `gaussian`, the
# default search of the Gaussian with the paper's rod. The final design is the better of its
# two best at the reference, 8 edges per cell.
targets:
  gaussian:
    surface: {kind: gaussian}
    rods: [10]
  hemisphere-lath:
    surface: {kind: hemisphere}
    rods: [10]
    search: &lath-search
      start: paper
      threads: 2
      fitness:
        rod: {preset: timber-lath}
        utilisation_limit: 1.0
        max_total_iterations: 2000   # thin laths in the full model need more Newton iterations
      cmaes: {max_evaluations: 300, restarts: 0}
      certification: {candidates: 2, max_iterations: 0}   # the full model has no sensitivities
  gaussian-lath:
    surface: {kind: gaussian}
    rods: [10]
    search: {<<: *lath-search, start: {design_of: gaussian}}
run_targets: [gaussian, hemisphere-lath, gaussian-lath]
optimizers: [cmaes]
seeds: [0]
search:
  cmaes: {max_evaluations: 1500, restarts: 2}   # as in config/config.yaml, for `gaussian`
reference:
  nodes_per_cell: 8
  snapshots: [0.0, 0.2, 1.0]
  eigenvalue: false
  max_total_iterations: 2000
studies: {solvers: none, accuracy: none}

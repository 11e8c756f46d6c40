# Reduced grid for CI (tiny budgets, quick to run). Self-contained, so it gives the same study
# whether or not it is merged over config/config.yaml:
#   snakemake -c2 --configfile config/smoke.yaml
# One paper target and one formula target, 10 rods, tiny budgets; both optimizers on the
# hemisphere so that the optimizer comparison is drawn; the quick variants of the two solver
# studies.
targets:
  hemisphere:
    surface: {kind: hemisphere}
    rods: [10]
    optimizers: [cmaes, ga]
  dome:
    surface: {formula: "0.3*cos(pi*sqrt(x**2 + y**2))", a: 0.5, b: 0.5}
    search:
      fitness: {radius_bounds: [0.1, 1.5]}
    rods: [10]
run_targets: [hemisphere, dome]
search:
  threads: 2      # two simulation workers, so CI runs the spawned-worker path
  ga: {population_size: 6, max_generations: 2, max_stall_generations: 2}
  cmaes: {max_evaluations: 10, restarts: 0}
  certification: {candidates: 2, max_iterations: 3}
  local_start_iterations: 3
reference:
  snapshots: [0.0, 0.2, 1.0]
  eigenvalue: false
studies: {solvers: quick, accuracy: quick}

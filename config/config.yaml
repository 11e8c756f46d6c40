# Default study: the paper's four targets with 10 rods and the Gaussian with 14-26 rods
# (Figs. 10-15, Table 2), CMA-ES at 4 edges per cell certified at the reference resolution,
# and a small GA run on the hemisphere for the optimizer comparison, plus the solver studies
# (Fig. 9 and speed against error). The same search settings serve every target, so a target
# added here gets them too. Every key is explained in config/README.md.
targets:
  hemisphere:
    surface: {kind: hemisphere}
    rods: [10]
    optimizers: [cmaes, ga]
  paraboloid:
    surface: {kind: paraboloid}
    rods: [10]
  gaussian:
    surface: {kind: gaussian}
    rods: [10, 14, 18, 22, 26]
  semi-ellipsoid:
    surface: {kind: semi-ellipsoid}
    rods: [10]

run_targets: null          # null: every target above
optimizers: [cmaes]
seeds: [0]

search:
  threads: 1
  fitness:
    strain_limit: 0.01
    nodes_per_cell: 4
  ga:
    population_size: 20
    max_generations: 10
    max_stall_generations: 5
  cmaes:
    max_evaluations: 1500
    restarts: 2

reference:
  solver: static
  nodes_per_cell: 32       # the accuracy study's choice: <= 1 mm and <= 1 % fitness error
  coarse_nodes_per_cell: 4 # nested from the search resolution
  snapshots: [0.0, 0.1, 0.2, 1.0]
  eigenvalue: true

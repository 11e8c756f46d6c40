# Default study: the paper's four targets with 10 rods and the Gaussian with 14-26 rods
# (Figs. 10-15, Table 2), CMA-ES with least-squares refinement, and a small GA run on the
# hemisphere for the optimizer comparison, plus the solver studies (Fig. 9 and speed against
# error). Every key is explained in config/README.md.
targets:
  hemisphere:
    surface: {kind: hemisphere}
    rods: [10]
    optimizers: [cmaes, ga]
    search:
      cmaes: {max_evaluations: 2000}
  paraboloid:
    surface: {kind: paraboloid}
    rods: [10]
    search:
      cmaes: {max_evaluations: 1500}
  gaussian:
    surface: {kind: gaussian}
    rods: [10, 14, 18, 22, 26]
    search_by_rods:
      - rods: [10]
        search:
          cmaes: {max_evaluations: 2000}
      - rods: [14, 18, 22, 26]             # 2 edges per cell: cheaper simulations on big grids
        search:
          fitness: {nodes_per_cell: 2}
      - rods: [22, 26]                     # a larger budget: the first valid design comes late
        search:
          cmaes: {max_evaluations: 1500}
      - rods: [26]                         # its initial chromosome strains beyond the limit: weigh
        search:                            # the excess 10x so the search leaves the strained region
          fitness: {shape_penalty_weight: 10}
  semi-ellipsoid:
    surface: {kind: semi-ellipsoid}
    rods: [10]
    search:
      cmaes: {max_evaluations: 2500}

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
    max_evaluations: 800
    restarts: 1
  refinement:
    max_evaluations: 3

reference:
  solver: static
  nodes_per_cell: 32       # the accuracy study's choice: <= 1 mm and <= 1 % fitness error
  snapshots: [0.0, 0.1, 0.2, 1.0]
  eigenvalue: true

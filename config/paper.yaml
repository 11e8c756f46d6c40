# The paper's GA settings (Table 1): 500 individuals, at most 150 generations, elite 0.05,
# crossover 0.65 (mutation 0.30), heuristic crossover ratio 1.4, uniform initial population,
# no refinement. Merged over config/config.yaml:
#   snakemake -c2 --configfile config/paper.yaml
# Up to 500 x 150 = 75,000 simulations per design: run it on a cluster (profiles/slurm/README.md).
optimizers: [ga]
targets:
  hemisphere:
    optimizers: [ga]
search:
  refine: false
  threads: 8
  ga:
    population_size: 500
    elite_fraction: 0.05
    crossover_fraction: 0.65
    crossover_ratio: 1.4
    max_generations: 150
    max_stall_generations: 50
    function_tolerance: 1.0e-6
    initial_spread: null
    stall_test: average_change

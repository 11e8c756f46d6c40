# Every design of the default study over seeds 0-3, merged over config/config.yaml: the same
# settings, four seeds per design, and the summary table gives best / median / worst per
# design. Run it into the default study's results (its seed-0 runs are reused, not repeated):
#   snakemake -c2 --configfile config/seeds.yaml
# The solver studies do not depend on the seed and are skipped here. The default study runs
# seed 0 only, to stay within 20 minutes on two cores.
seeds: [0, 1, 2, 3]
studies: {solvers: none, accuracy: none}

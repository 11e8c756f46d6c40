# The default study's designs over seeds 0-3: merged over config/config.yaml, so every design
# (target x rods x optimizer) runs with the same settings and four seeds, and the summary
# table gives best / median / worst per design. Run it into the default study's results
# (its seed-0 runs are reused, not repeated):
#   snakemake -c2 --configfile config/seeds.yaml
# The solver studies do not depend on the seed and are skipped here.
seeds: [0, 1, 2, 3]
studies: {solvers: none, accuracy: none}

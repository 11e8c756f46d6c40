# The default study's 10-rod hemisphere (CMA-ES and GA), paraboloid and Gaussian designs over
# seeds 0-3, merged over config/config.yaml: the same settings, four seeds per design, and the
# summary table gives best / median / worst per design. Run it into the default study's results
# (its seed-0 runs are reused, not repeated):
#   snakemake -c2 --configfile config/seeds.yaml
# Left out to keep it within an hour on two cores: the 14-26-rod Gaussians (most of the study's
# search time) and the semi-ellipsoid, whose search finds no valid design (docs/limitations.md).
# The solver studies do not depend on the seed and are skipped here.
seeds: [0, 1, 2, 3]
run_targets: [hemisphere, paraboloid, gaussian]
targets:
  gaussian: {rods: [10]}
studies: {solvers: none, accuracy: none}

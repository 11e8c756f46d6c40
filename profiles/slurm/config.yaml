# Run the study on a SLURM cluster:  snakemake --profile profiles/slurm
# (needs snakemake-executor-plugin-slurm, a dependency of gridshell). See README.md here.
# Threads come from the config (search.threads for the design jobs); runtime and mem_mb from
# the rules' resources, sized from measured job benchmarks (README.md here, "Job sizes").
executor: slurm
jobs: 50
latency-wait: 60
retries: 1
rerun-incomplete: true
printshellcmds: true
default-resources:
  slurm_partition: "compute"

# What the single-host test cluster (tests/cluster/start-slurm.sh) changes in profiles/slurm;
# later profiles override earlier ones key by key:
#   snakemake --profile profiles/slurm --profile tests/cluster/profile --configfile ...
slurm-status-command: squeue               # no accounting database: squeue (MinJobAge=600)
slurm-init-seconds-before-status-checks: 2
slurm-keep-successful-logs: true
retries: 0                                 # a cancelled job stops the run; the next run resumes it

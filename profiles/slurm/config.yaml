# `snakemake --profile profiles/slurm all`: one SLURM job per rule instance through
# snakemake-executor-plugin-slurm. Set your account/partition below (or with
# --default-resources on the command line); every rule declares threads, mem_mb and runtime.
executor: slurm
jobs: 100
latency-wait: 60
printshellcmds: true
show-failed-logs: true
rerun-incomplete: true
retries: 1
default-resources:
  slurm_account: "your_account"      # replace, e.g. with `sacctmgr show assoc user=$USER`
  slurm_partition: "your_partition"  # replace with a CPU partition of your cluster
  mem_mb: 1000
  runtime: 30

# A stand-in for a batch scheduler, for testing the cluster path on one machine:
# Snakemake's cluster-generic executor hands each job script to profiles/local-cluster/submit.sh,
# which starts it detached and prints a job id, as sbatch/qsub would.
executor: cluster-generic
cluster-generic-submit-cmd: "profiles/local-cluster/submit.sh"
jobs: 2
latency-wait: 10
printshellcmds: true
show-failed-logs: true
default-resources:
  mem_mb: 1000
  runtime: 30

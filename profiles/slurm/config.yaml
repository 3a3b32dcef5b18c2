# `snakemake --profile profiles/slurm all`: one SLURM job per rule instance through
# snakemake-executor-plugin-slurm (2.x); tables, figures and the report run locally (localrules).
# Tested against a real one-node SLURM by tests/slurm/run_slurm_test.sh.
executor: slurm
jobs: 100                  # at most this many SLURM jobs queued or running at once
latency-wait: 60           # shared file systems can show a job's outputs late; NOTE: a
                           # latency-wait in profiles/default/ wins over this one (see below)
printshellcmds: true
show-failed-logs: true
rerun-incomplete: true
retries: 1                 # one resubmission per failed job (e.g. a node failure)

# Where the jobs go: replace the two placeholders ONCE, in the `initial` entry; the other rules
# reuse it (YAML alias *cluster). `sacctmgr show assoc user=$USER format=account,partition`
# lists yours. Without accounting (no slurmdbd) an account is not checked but still harmless.
# Dropping slurm_account lets SLURM use your default account; dropping slurm_partition lets the
# plugin take the cluster's default partition.
# These are set per rule (set-resources), not in default-resources, because Snakemake also
# loads the workflow profile profiles/default/ automatically, and every key set there replaces
# the same key of this profile as a whole: its default-resources would silently drop an account
# and partition given in this file's default-resources. A rule added to the workflow that runs
# as a SLURM job gets a line here too (otherwise it goes to the plugin's defaults).
set-resources:
  initial: &cluster
    slurm_account: "your_account"      # replace, e.g. with the account from sacctmgr above
    slurm_partition: "your_partition"  # replace with a CPU partition of your cluster
  relax: *cluster
  simulate: *cluster
  reference: *cluster
  fields: *cluster

# Memory and wall time of rules that do not state them (the SPH rules state theirs from
# config.yaml: resources.mem_mb_per_run, runtime_min_per_run). In effect only with
# `--workflow-profile none`; otherwise profiles/default/'s default-resources apply. A
# `--default-resources` on the command line replaces the whole mapping: repeat mem_mb, runtime.
default-resources:
  mem_mb: 1000
  runtime: 30

# Job states: the plugin asks `sacct` whenever the sacct command exists, which needs SLURM
# accounting (slurmdbd). On a cluster without it, sacct fails and the jobs are never seen to
# finish: uncomment the next line (squeue keeps finished jobs for MinJobAge, default 300 s, and
# the plugin needs MinJobAge >= 120 s, else it falls back to sacct).
# slurm-status-command: squeue
# slurm-init-seconds-before-status-checks: 40   # first status query after submission [s]
# slurm-keep-successful-logs: true   # keep .snakemake/slurm_logs/ of successful jobs too

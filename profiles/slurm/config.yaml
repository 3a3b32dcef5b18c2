# `snakemake --profile profiles/slurm all`: one SLURM job per rule instance through
# snakemake-executor-plugin-slurm (2.x); the localrules (tables, figures, report, animations)
# run on the submitting machine. Tested against a real one-node SLURM by
# tests/slurm/run_slurm_test.sh.
#
# Snakemake also loads the workflow profile profiles/default/ by itself, and each key set there
# replaces the same key of this file as a whole: its latency-wait (5 s) and default-resources
# win over the ones below. Hence the account and partition are set per rule (set-resources),
# which profiles/default/ does not set. For this file's latency-wait and default-resources, run
# `snakemake --profile profiles/slurm --workflow-profile none all`.
executor: slurm
jobs: 100                  # at most this many SLURM jobs queued or running at once
latency-wait: 60           # [s] a shared file system can show a job's outputs late (see above)
printshellcmds: true
show-failed-logs: true
rerun-incomplete: true
retries: 1                 # one resubmission of a failed job (a node failure, a time limit):
                           # an SPH job resumes from its last checkpoint (resources.checkpoint_every)
# Wall time per job: the SPH rules (initial layout aside) ask for resources.runtime_min_per_run
# minutes of config.yaml times the attempt (30, then 60 on the retry); the others as below.

# Where the jobs go: replace the two placeholders once, in the `initial` entry; the other rules
# reuse it (YAML alias *cluster). `sacctmgr show assoc user=$USER format=account,partition`
# lists yours. The plugin checks the account with sacctmgr/sshare; on a cluster without
# accounting (no slurmdbd) it cannot and passes it through unchecked (harmless). Removing
# slurm_account submits with your default account, removing slurm_partition with the cluster's
# default partition. A rule added to the workflow that runs as a SLURM job (not a localrule)
# needs an entry here too; tests/slurm/run_slurm_test.sh fails when one is missing.
set-resources:
  initial: &cluster
    slurm_account: "your_account"      # replace, e.g. with the account from sacctmgr above
    slurm_partition: "your_partition"  # replace with a CPU partition of your cluster
  relax: *cluster
  pack: *cluster
  simulate: *cluster
  reference: *cluster
  fields: *cluster
  layout_quality: *cluster
  simulate_variant: *cluster
  fields_variant: *cluster
  sensitivity_table: *cluster

# Memory and wall time of rules that state none (the SPH rules state theirs from config.yaml:
# resources.mem_mb_per_run, runtime_min_per_run). Only with `--workflow-profile none`, see
# above. A `--default-resources` on the command line replaces the whole mapping.
default-resources:
  mem_mb: 1000
  runtime: 30              # [min]

# Job states: the plugin queries `sacct` whenever that command exists, which needs SLURM
# accounting (slurmdbd). Without accounting sacct fails, the plugin never sees a job finish and
# Snakemake waits forever: uncomment the next line there. squeue shows a finished job for
# MinJobAge (SLURM's default 300 s); below 3 x init-seconds-before-status-checks (120 s by
# default) the plugin switches back to sacct.
# slurm-status-command: squeue
# slurm-init-seconds-before-status-checks: 40   # [s] until the first status query
# slurm-keep-successful-logs: true   # keep .snakemake/slurm_logs/ of successful jobs too

# Portable defaults, picked up automatically by `snakemake` in this directory.
printshellcmds: true
show-failed-logs: true
rerun-incomplete: true
keep-going: false
latency-wait: 5
default-resources:         # what a rule does not state (SPH rules state their own from config)
  mem_mb: 1000
  runtime: 10

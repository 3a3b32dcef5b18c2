# Portable defaults, picked up automatically by `snakemake` in this directory. Snakemake also
# loads this workflow profile under `--profile profiles/slurm` and lets its keys win, so it sets
# nothing a cluster profile needs to set (resources, latency-wait, executor).
printshellcmds: true
show-failed-logs: true
rerun-incomplete: true
keep-going: false

# Portable defaults, picked up automatically by `snakemake` in this directory.
printshellcmds: true
show-failed-logs: true
rerun-incomplete: true
keep-going: false
latency-wait: 5

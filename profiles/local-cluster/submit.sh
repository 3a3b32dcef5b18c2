#!/usr/bin/env bash
# Minimal "scheduler": run the Snakemake job script (last argument) detached, print a job id.
set -euo pipefail
jobscript="${@: -1}"
mkdir -p logs/local-cluster
id="local-$$-$(date +%s%N)"
nohup bash "$jobscript" > "logs/local-cluster/$id.out" 2>&1 < /dev/null &
echo "$id"

#!/usr/bin/env bash
# The SLURM profile against a real scheduler: a single-node SLURM (Debian's munge, slurmctld,
# slurmd, slurm-client) on localhost runs three cases of the study through
# `snakemake --profile profiles/slurm`, one of them past its time limit so that it completes on
# the profile's retry from its checkpoint, a second copy runs the same targets locally, and the
# run files must agree bit for bit. Installs what it needs (as root), stops every daemon it
# started and removes its temp dir, also on failure. See tests/slurm/README.md.
#
#   bash tests/slurm/run_slurm_test.sh     # as root; 6-8 min on 2 cores, apt install included
#
# Environment: VENV (default <repo>/.venv), KEEP_TMP=1 keeps the temp dir for inspection,
# SLURM_TEST_PORT (default 6817; slurmd uses the next port), SLURM_RUN_TIMEOUT and
# LOCAL_RUN_TIMEOUT (default 600 and 420 s: the two snakemake runs), LONG_RUN_SECONDS (default
# 130: the work of the run that outlasts its one-minute limit).
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
VENV="${VENV:-$REPO/.venv}"
PY="$VENV/bin/python"
SNAKEMAKE="$VENV/bin/snakemake"
PORT="${SLURM_TEST_PORT:-6817}"
SLURM_RUN_TIMEOUT="${SLURM_RUN_TIMEOUT:-600}"   # [s] limits of the two snakemake runs
LOCAL_RUN_TIMEOUT="${LOCAL_RUN_TIMEOUT:-420}"
T0=$SECONDS

passed=0
failed=0
log() { printf '[slurm-test %4ds] %s\n' "$((SECONDS - T0))" "$*"; }
die() { log "ERROR: $*"; echo "slurm: $passed passed, $((failed + 1)) failed"; exit 1; }

[ "$(id -u)" -eq 0 ] || die "run as root (installs packages, runs slurmd)"
[ -x "$PY" ] && [ -x "$SNAKEMAKE" ] || die "no $SNAKEMAKE: run 'make test' (or pip install -e '.[test]') first"
"$PY" -c "import snakemake_executor_plugin_slurm, h5py, yaml" \
    || die "snakemake-executor-plugin-slurm, h5py or yaml missing from $VENV"

TMP="$(mktemp -d /tmp/slurm-test.XXXXXX)"
chmod 0755 "$TMP"   # munged checks the permissions of the directories it uses
PIDS=()          # daemons started here, in start order
RESULT=1
STEPD_BEFORE=""  # slurmstepd processes that were there before (none, normally)
ADDED_POLICY=0   # 1 while our /usr/sbin/policy-rc.d keeps apt from starting daemons

cleanup() {
    local rc=$?
    set +e
    [ "$ADDED_POLICY" = 1 ] && rm -f /usr/sbin/policy-rc.d
    # cancel whatever is still queued or running (a failed run), then stop the daemons
    if [ "${#PIDS[@]}" -gt 1 ] && [ -f "${SLURM_CONF:-}" ]; then
        timeout 10 scancel --full --quiet --user=root >/dev/null 2>&1
        for _ in $(seq 30); do   # until no job of ours is left on the node
            [ -z "$(timeout 5 squeue -h -t running,completing -o %i 2>/dev/null)" ] && break
            sleep 0.5
        done
    fi
    local pid i
    for ((i = ${#PIDS[@]} - 1; i >= 0; i--)); do   # reverse order: slurmd, slurmctld, munged
        pid="${PIDS[$i]}"
        kill -TERM "$pid" 2>/dev/null
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
        kill -KILL "$pid" 2>/dev/null
        wait "$pid" 2>/dev/null
    done
    # a slurmstepd outlives slurmd by design: end those that appeared after our slurmd started
    if [ "${#PIDS[@]}" -ge 3 ]; then
        for pid in $(pgrep -x slurmstepd 2>/dev/null); do
            case " $STEPD_BEFORE " in *" $pid "*) ;; *) kill -KILL "$pid" 2>/dev/null ;; esac
        done
    fi
    if [ "$RESULT" -ne 0 ] && [ -d "$TMP/log" ]; then
        for f in "$TMP"/log/*.log; do
            echo "----- tail of $f"; tail -n 30 "$f"
        done
    fi
    if [ "${KEEP_TMP:-0}" = 1 ]; then
        log "kept $TMP"
    else
        rm -rf "$TMP"
    fi
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# ---------------------------------------------------------------------------------------------
# 1. packages: munge, slurmctld, slurmd, slurm-client (sbatch, squeue, sacct, scontrol, sinfo).
#    No slurmdbd/database: the test uses `squeue` for job states (see README.md).
# ---------------------------------------------------------------------------------------------
need_install=0
for bin in munged slurmctld slurmd sbatch squeue scontrol sinfo; do
    command -v "$bin" >/dev/null || need_install=1
done
if [ "$need_install" = 1 ]; then
    log "installing munge slurmctld slurmd slurm-client"
    # keep the packages' postinst from starting the system-wide daemons
    if [ ! -e /usr/sbin/policy-rc.d ]; then
        printf '#!/bin/sh\nexit 101\n' > /usr/sbin/policy-rc.d
        chmod +x /usr/sbin/policy-rc.d
        ADDED_POLICY=1
    fi
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends munge slurmctld slurmd slurm-client >/dev/null
    [ "$ADDED_POLICY" = 1 ] && rm -f /usr/sbin/policy-rc.d && ADDED_POLICY=0
    log "installed $(dpkg-query -W -f='${Package} ${Version}\n' slurmctld | tr '\n' ' ')"
else
    log "SLURM and munge already installed: $(dpkg-query -W -f='${Package} ${Version}' slurmctld 2>/dev/null || echo "slurmctld $(slurmctld -V)")"
fi

# ---------------------------------------------------------------------------------------------
# 2. a private munged and a one-node cluster, everything under $TMP
# ---------------------------------------------------------------------------------------------
HOST="$(hostname -s)"
for port in "$PORT" "$((PORT + 1))"; do   # a system SLURM would answer here
    if (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; then
        die "port $port is in use: set SLURM_TEST_PORT to a free pair of ports"
    fi
done
STEPD_BEFORE="$(pgrep -x slurmstepd 2>/dev/null | tr '\n' ' ' || true)"
mkdir -p "$TMP"/{munge,state,spool,log}
chmod 0755 "$TMP/munge"   # clients need to reach the socket
dd if=/dev/urandom of="$TMP/munge/munge.key" bs=1024 count=1 status=none
chmod 0400 "$TMP/munge/munge.key"
MUNGE_SOCKET="$TMP/munge/munge.socket"
munged --foreground --force --key-file="$TMP/munge/munge.key" --socket="$MUNGE_SOCKET" \
    --pid-file="$TMP/munge/munged.pid" --seed-file="$TMP/munge/munged.seed" \
    --log-file="$TMP/log/munged.log" >"$TMP/log/munged.out" 2>&1 &
PIDS+=($!)
for _ in $(seq 50); do [ -S "$MUNGE_SOCKET" ] && break; sleep 0.1; done
[ -S "$MUNGE_SOCKET" ] || die "munged did not start"
munge --socket="$MUNGE_SOCKET" -n | unmunge --socket="$MUNGE_SOCKET" >/dev/null || die "munge round trip failed"

# the node as slurmd sees it (CPUs, sockets, cores, threads), memory minus a margin
NODE_HW="$(slurmd -C | head -n1 | sed -e 's/^NodeName=[^ ]* //' -e 's/ RealMemory=[0-9]*//')"
MEM_TOTAL="$(free -m | awk '/^Mem:/ {print $2}')"
MEM_NODE=$((MEM_TOTAL - MEM_TOTAL / 10 - 256))
export SLURM_CONF="$TMP/slurm.conf"
cat > "$SLURM_CONF" <<EOF
# written by tests/slurm/run_slurm_test.sh
ClusterName=snaketest
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$MUNGE_SOCKET
StateSaveLocation=$TMP/state
SlurmdSpoolDir=$TMP/spool
SlurmctldPidFile=$TMP/slurmctld.pid
SlurmdPidFile=$TMP/slurmd.pid
SlurmctldLogFile=$TMP/log/slurmctld.log
SlurmdLogFile=$TMP/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# no cgroups in a sandbox or a CI container
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
# no slurmdbd: job states come from slurmctld (squeue), kept for MinJobAge after the end
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MinJobAge=600
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SlurmctldTimeout=30
SlurmdTimeout=60
# a job past its time limit gets SIGTERM, then SIGKILL after KillWait (default 30 s)
KillWait=5
NodeName=$HOST NodeAddr=127.0.0.1 $NODE_HW RealMemory=$MEM_NODE State=UNKNOWN
PartitionName=debug Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
log "slurm.conf: node $HOST $NODE_HW RealMemory=$MEM_NODE, partition debug, ports $PORT/$((PORT + 1))"

# snakemake-executor-plugin-slurm-jobstep (0.6.x) drops every SLURM_* variable, SLURM_CONF
# included, before its `srun` inside a job; a real cluster has /etc/slurm/slurm.conf. Rather
# than write to /etc, the jobs find an srun on PATH that knows the test's config.
mkdir -p "$TMP/bin"
printf '#!/bin/sh\nSLURM_CONF=%q exec %q "$@"\n' "$SLURM_CONF" "$(command -v srun)" > "$TMP/bin/srun"
chmod +x "$TMP/bin/srun"
export PATH="$TMP/bin:$PATH"

slurmctld -D -f "$SLURM_CONF" >"$TMP/log/slurmctld.out" 2>&1 &
PIDS+=($!)
for _ in $(seq 60); do scontrol ping >/dev/null 2>&1 && break; sleep 0.5; done
scontrol ping | grep -q UP || die "slurmctld did not come up"
slurmd -D -f "$SLURM_CONF" >"$TMP/log/slurmd.out" 2>&1 &
PIDS+=($!)

state=""
for i in $(seq 120); do
    state="$(sinfo -h -N -n "$HOST" -o '%T' 2>/dev/null | head -n1)"
    case "$state" in
        idle) break ;;
        down*|drain*|unknown*)
            [ $((i % 10)) = 0 ] && scontrol update nodename="$HOST" state=resume 2>/dev/null || true ;;
    esac
    sleep 0.5
done
[ "$state" = idle ] || die "node $HOST is '$state', not idle, after 60 s"
log "SLURM up: $(sinfo -h -o '%P %a %D %T %c CPUs %m MB')"

# ---------------------------------------------------------------------------------------------
# 3. two copies of the workflow with a tiny study
# ---------------------------------------------------------------------------------------------
TARGETS=(results/runs/paper/regular_8/run.h5 results/runs/paper/random_8/run.h5
         results/runs/paper/regular_8/fields.h5 results/runs/paper/random_8/fields.h5
         results/runs/tvf/random_30/run.h5)
# The tvf random 30^2 run is made to outlast its one-minute SLURM time limit (about
# LONG_RUN_SECONDS of work): killed at the limit, it must finish on the profile's retry (two
# minutes) from its checkpoint, with the bits of the local, unbroken run.
LONG_RUN_SECONDS="${LONG_RUN_SECONDS:-130}"
N_JOBS=10          # sbatch submissions: 7 + the long run's initial layout + its two attempts
N_COMPLETED=9      # all but the long run's first attempt

# steps of the long run: LONG_RUN_SECONDS of work at this machine's speed (one thread)
"$VENV/bin/sphcore" run --scheme tvf --distribution random --n 30 --steps 3000 --quiet \
    -o "$TMP/calibrate.h5" >/dev/null 2>&1 || die "the calibration run of tvf random 30^2 failed"
LONG_STEPS="$("$PY" -c "import h5py, sys; w = h5py.File(sys.argv[1]).attrs['wall_seconds']; print(int(3000 * $LONG_RUN_SECONDS / w))" "$TMP/calibrate.h5")"
export LONG_STEPS
log "long run: $LONG_STEPS steps of tvf random 30^2 (about ${LONG_RUN_SECONDS}s here)"

make_copy() {   # make_copy DEST: the workflow, its package and a tiny config.yaml
    local dest="$1"
    mkdir -p "$dest"
    cp -a "$REPO/Snakefile" "$REPO/config.yaml" "$REPO/workflow" "$REPO/profiles" "$REPO/sphcore" "$dest/"
    find "$dest" -name __pycache__ -prune -exec rm -rf {} +
    "$PY" - "$dest/config.yaml" <<'PYEOF'
import os
import sys

import yaml

path = sys.argv[1]
with open(path) as fh:
    cfg = yaml.safe_load(fh)
tiny = {
    "study": {"schemes": ["paper", "tvf"], "distributions": ["regular", "random"],
              "resolutions": [8, 30], "seeds": [1]},
    "numerics": {"snapshots": 2, "paper": {"steps": 60},
                 "tvf": {"steps": int(os.environ["LONG_STEPS"])}},
    # one minute per SPH job (two on the retry): the long run hits it
    "resources": {"runtime_min_per_run": 1},
    "relaxation": {"cases": []},
    "reference": {"n_cells": 8, "grid_n": 21, "line_n": 101},
    "postprocessing": {"grid_n": 10, "dpi": 60},
}


def merge(base, new):
    for key, value in new.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            merge(base[key], value)
        else:
            base[key] = value


merge(cfg, tiny)
# sections that name cases of the study (relaxation, packing, sensitivity, ... as the
# workflow grows) follow the tiny study: no extra twins, the tiny resolutions and layouts
for name, section in cfg.items():
    if name == "study" or not isinstance(section, dict):
        continue
    if isinstance(section.get("cases"), list):
        section["cases"] = []
    if isinstance(section.get("resolutions"), list):
        section["resolutions"] = list(tiny["study"]["resolutions"])
    if isinstance(section.get("distributions"), list):
        section["distributions"] = [d for d in section["distributions"]
                                    if d in tiny["study"]["distributions"]] \
            or list(tiny["study"]["distributions"])
cfg["numerics"]["paper"]["t_end"] = None  # paper: an end time would win over steps (tvf: steps win)
with open(path, "w") as fh:
    yaml.safe_dump(cfg, fh, sort_keys=False)
PYEOF
}

# the copies import their own sphcore (PYTHONPATH wins over the editable install); the
# SLURM jobs inherit it through sbatch --export=ALL
export PYTHONPATH="$TMP/wf_slurm${PYTHONPATH:+:$PYTHONPATH}"

dry_ok=0
for attempt in 1 2 3; do
    rm -rf "$TMP/wf_slurm" "$TMP/wf_local"
    make_copy "$TMP/wf_slurm"
    cp -a "$TMP/wf_slurm" "$TMP/wf_local"   # the same snapshot of the repository in both
    if (cd "$TMP/wf_slurm" && "$SNAKEMAKE" -n -q --cores 1 "${TARGETS[@]}" >"$TMP/log/dryrun.log" 2>&1); then
        dry_ok=1
        break
    fi
    log "dry run of the copied workflow failed (attempt $attempt):"
    tail -n 15 "$TMP/log/dryrun.log"
    [ "$attempt" -lt 3 ] && { log "the repository may be mid-edit: retrying in 120 s"; sleep 120; }
done
[ "$dry_ok" = 1 ] || die "the copied workflow does not build a DAG"
log "workflow copied to $TMP/wf_slurm and $TMP/wf_local"

# ---------------------------------------------------------------------------------------------
# 4. through SLURM: the profile as a user has it, the two placeholders replaced as a user does
#    (in the copy), profiles/default/ loaded as Snakemake always does. On the command line only
#    what this cluster needs: squeue for job states (no slurmdbd here), a short first status
#    check (speed) and the job logs kept (for the check below).
# ---------------------------------------------------------------------------------------------
ACCOUNT=snaketest
PARTITION=debug
PROFILE="$TMP/wf_slurm/profiles/slurm/config.yaml"
grep -q '"your_account"' "$PROFILE" && grep -q '"your_partition"' "$PROFILE" \
    || die "profiles/slurm/config.yaml has no \"your_account\"/\"your_partition\" placeholders"
sed -i -e "s/\"your_account\"/\"$ACCOUNT\"/" -e "s/\"your_partition\"/\"$PARTITION\"/" "$PROFILE"

log "snakemake --profile profiles/slurm (5 targets, $N_JOBS SLURM jobs, one killed at its time limit)"
t_slurm=$SECONDS
(
    cd "$TMP/wf_slurm"
    # snakemake ignores SIGTERM while it waits for jobs: -k sends SIGKILL 30 s later
    timeout -k 30 "$SLURM_RUN_TIMEOUT" "$SNAKEMAKE" --profile profiles/slurm "${TARGETS[@]}" \
        --slurm-status-command squeue \
        --slurm-init-seconds-before-status-checks 5 \
        --slurm-keep-successful-logs
) >"$TMP/log/snakemake_slurm.log" 2>&1 || {
    rc=$?
    tail -n 60 "$TMP/log/snakemake_slurm.log"
    [ "$rc" -eq 124 ] || [ "$rc" -eq 137 ] && die "snakemake --profile profiles/slurm timed out after ${SLURM_RUN_TIMEOUT}s"
    die "snakemake --profile profiles/slurm failed (exit $rc)"
}
t_slurm=$((SECONDS - t_slurm))
log "SLURM run finished in ${t_slurm}s"

# ---------------------------------------------------------------------------------------------
# 5. the same targets locally, then compare
# ---------------------------------------------------------------------------------------------
t_local=$SECONDS
(
    cd "$TMP/wf_local"
    PYTHONPATH="$TMP/wf_local" timeout -k 30 "$LOCAL_RUN_TIMEOUT" "$SNAKEMAKE" -j2 "${TARGETS[@]}"
) >"$TMP/log/snakemake_local.log" 2>&1 || {
    rc=$?
    tail -n 60 "$TMP/log/snakemake_local.log"
    [ "$rc" -eq 124 ] || [ "$rc" -eq 137 ] && die "local snakemake run timed out after ${LOCAL_RUN_TIMEOUT}s"
    die "local snakemake run failed (exit $rc)"
}
t_local=$((SECONDS - t_local))
log "local run finished in ${t_local}s"

check() {   # check NAME COMMAND...: one test case
    local name="$1"; shift
    if "$@"; then
        log "ok   $name"; passed=$((passed + 1))
    else
        log "FAIL $name"; failed=$((failed + 1))
    fi
}

jobs_through_sbatch() {
    # N_JOBS jobs accepted by slurmctld; N_COMPLETED exited 0 and are COMPLETED with the
    # profile's account and partition; one (the long run's first attempt) ended in TIMEOUT;
    # one plugin log each
    local submitted completed logs table n_ok n_timeout
    submitted="$(grep -c '_slurm_rpc_submit_batch_job: JobId=' "$TMP/log/slurmctld.log" || true)"
    completed="$(grep -cE '_job_complete: JobId=[0-9]+ WEXITSTATUS 0' "$TMP/log/slurmctld.log" || true)"
    logs="$(find "$TMP/wf_slurm/.snakemake/slurm_logs" -name '*.log' 2>/dev/null | wc -l)"
    table="$(squeue --states=all -h -o '%i|%T|%a|%P|%M|%l|%N' | sort -n)"
    n_ok="$(grep -c "|COMPLETED|$ACCOUNT|$PARTITION|" <<<"$table" || true)"
    n_timeout="$(grep -c "|TIMEOUT|$ACCOUNT|$PARTITION|" <<<"$table" || true)"
    log "     slurmctld: $submitted submitted, $completed exited 0; $logs job logs in .snakemake/slurm_logs"
    log "     squeue (id|state|account|partition|time|limit|node):"
    sed 's/^/       /' <<<"$table"
    [ "$submitted" -eq "$N_JOBS" ] && [ "$completed" -eq "$N_COMPLETED" ] \
        && [ "$logs" -eq "$N_JOBS" ] && [ "$n_ok" -eq "$N_COMPLETED" ] && [ "$n_timeout" -eq 1 ]
}

long_run_resumed() {
    # the long run's log: its retry continued from a checkpoint of the killed attempt
    local line
    line="$(grep -h 'resumed from step' "$TMP/wf_slurm/logs/simulate/tvf/random_30.log" || true)"
    log "     logs/simulate/tvf/random_30.log: ${line:-no 'resumed from step' line}"
    [ -n "$line" ] && [ ! -e "$TMP/wf_slurm/results/runs/tvf/random_30/run.checkpoint.h5" ]
}

compare_runs() {
    "$PY" - "$TMP/wf_slurm" "$TMP/wf_local" <<'PYEOF'
import sys

import h5py
import numpy as np

slurm, local = sys.argv[1], sys.argv[2]
ok = True
for case in ("paper/regular_8", "paper/random_8", "tvf/random_30"):
    path = f"results/runs/{case}/run.h5"
    with h5py.File(f"{slurm}/{path}") as a, h5py.File(f"{local}/{path}") as b:
        names = []
        a.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
        for name in names:  # every dataset: final state, snapshots, history
            x, y = a[name][()], b[name][()]
            same = x.shape == y.shape and x.dtype == y.dtype and x.tobytes() == y.tobytes()
            if name.startswith("final/") or not same:
                print(f"     {case} {name}: shape {x.shape}, bit-identical: {same}"
                      + ("" if same else f", max |diff| {np.max(np.abs(x - y)):.3e}"))
            ok = ok and same
        print(f"     {case}: {len(names)} datasets compared, steps_done {a.attrs['steps_done']}")
sys.exit(0 if ok else 1)
PYEOF
}

fields_present() {
    local f
    for f in "${TARGETS[@]}"; do
        [ -s "$TMP/wf_slurm/$f" ] && [ -s "$TMP/wf_local/$f" ] || { log "     missing $f"; return 1; }
    done
}

profile_covers_rules() {
    # every rule that becomes a SLURM job (not a localrule, not an input-only target) has the
    # account and partition in the profile's set-resources (a new rule left out would be
    # submitted without them)
    (cd "$TMP/wf_slurm" && "$PY" - "$ACCOUNT" "$PARTITION" <<'PYEOF'
import sys
from pathlib import Path

import yaml
from snakemake.api import SnakemakeApi
from snakemake.settings.types import OutputSettings, ResourceSettings

account, partition = sys.argv[1:3]
with open("profiles/slurm/config.yaml") as fh:
    profile = yaml.safe_load(fh)
set_resources = profile.get("set-resources") or {}
with SnakemakeApi(OutputSettings()) as api:
    workflow = api.workflow(resource_settings=ResourceSettings(), snakefile=Path("Snakefile"),
                            workdir=Path("."))._workflow
    remote = sorted(r.name for r in workflow.rules
                    if not r.norun and r.name not in workflow._localrules)
missing = [name for name in remote
           if (set_resources.get(name) or {}).get("slurm_account") != account
           or set_resources[name].get("slurm_partition") != partition]
print(f"     rules submitted to SLURM: {' '.join(remote)}")
if missing:
    print(f"     missing from set-resources in profiles/slurm/config.yaml: {' '.join(missing)}")
sys.exit(1 if missing else 0)
PYEOF
    )
}

check "all $N_JOBS jobs went through sbatch ($N_COMPLETED completed, one timed out)" jobs_through_sbatch
check "the profile gives every SLURM rule the account and partition" profile_covers_rules
check "runs and fields exist in both copies" fields_present
check "the long run hit its time limit and its retry resumed from the checkpoint" long_run_resumed
check "every dataset of the SLURM and local runs is bit-identical" compare_runs

log "total ${SECONDS}s (SLURM run ${t_slurm}s, local run ${t_local}s)"
echo "slurm: $passed passed, $failed failed"
[ "$failed" -eq 0 ] && RESULT=0
exit "$RESULT"

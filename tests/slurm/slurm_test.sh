#!/usr/bin/env bash
# make slurm-test: a sweep through `hydra/launcher=slurm` (Hydra's submitit plugin) on a real Slurm.
#
#  1. If `sinfo` answers, that cluster is used (its default partition; nothing is installed or started).
#     Otherwise, as root: install slurmctld, slurmd and munge (apt, only what is missing) and start a
#     private single-node cluster in a temporary folder: its own munge key and socket, a slurm.conf
#     with this machine's node (`slurmd -C`), free ports, no accounting; SLURM_CONF points to it.
#  2. Run a 4-job sweep, check every job's log (status completed, run.h5 and metrics.json readable by
#     cable_yaw.load_run) and `cable-yaw sweep-report` on the folder.
#  3. Run the same command again: every job must be skipped (its finished log reused, unchanged).
#  4. Stop what it started (jobs, daemons, temporary folder), on success and on failure (trap).
#
# Time is bounded: SLURM_TEST_TIMEOUT_S (default 300 s) per sweep, fixed bounds on every wait.
# KEEP=1 keeps the temporary folder. It lives in tests/ (not benchmarks/): it asserts, it measures
# nothing; pytest does not collect it (it needs root and minutes, and installs system packages).
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
VENV=${VENV:-$ROOT/.venv}
CY=$VENV/bin/cable-yaw
PY=$VENV/bin/python
CHECK=$ROOT/tests/slurm/check_sweep.py
SWEEP_TIMEOUT_S=${SLURM_TEST_TIMEOUT_S:-300}
PACKAGES=(slurmctld slurmd munge)
SACCT='Bypassing sacct error|^Slurm accounting storage is disabled' # expected without accounting
T0=$(date +%s)

exec 3>&1 # log() writes here even where a caller's output goes to /dev/null
log() { printf '[slurm-test %3ss] %s\n' "$(($(date +%s) - T0))" "$*" >&3; }
fail() {
    log "FAIL: $*"
    exit 1
}

gone() { ! kill -0 "$1" 2>/dev/null || [[ "$(ps -o stat= -p "$1" 2>/dev/null)" == Z* ]]; }

stop_pid() { # TERM, up to 10 s to exit, then KILL
    kill -TERM "$1" 2>/dev/null || return 0
    for _ in $(seq 20); do
        gone "$1" && break
        sleep 0.5
    done
    gone "$1" || kill -KILL "$1" 2>/dev/null || true
    wait "$1" 2>/dev/null || true # our own children: reap them
}

stop_stale() { # daemons of an earlier run that was killed (SIGKILL: no trap), identified by its folder
    local dir pid
    for dir in "${TMPDIR:-/tmp}"/cable-yaw-slurm.*; do
        [ -f "$dir/owner.pid" ] && ! kill -0 "$(cat "$dir/owner.pid")" 2>/dev/null || continue
        # its jobs first (their slurmstepd would outlive slurmd), while its slurmctld may still answer
        SLURM_CONF=$dir/slurm.conf timeout 10 scancel --quiet --user="$(id -un)" 2>/dev/null && sleep 2
        for pid in $(cat "$dir/sweep.pid" "$dir/daemons.pids" 2>/dev/null); do # TERM: timeout passes it on
            if tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null | grep -qF "$dir/"; then
                stop_pid "$pid"
                echo "[slurm-test] stopped pid $pid left by a killed earlier run ($dir)"
            fi
        done
        rm -rf "$dir" || true
    done
}
stop_stale

WORK=$(mktemp -d "${TMPDIR:-/tmp}/cable-yaw-slurm.XXXXXX")
echo $$ >"$WORK/owner.pid"
chmod 755 "$WORK" # munged wants every directory above its socket readable by all
OURS=0            # 1 when this script started the cluster
PIDS=()           # daemons started here, in start order
POLICY_RC=""      # a policy-rc.d written here (keeps apt from starting services)
SWEEP=""          # the sweep folder
SWEEP_RM=""       # a sweep folder outside $WORK, removed at the end
CHILD=""          # the running sweep command (timeout's pid)
RUNNING_OUT=""    # its output file

diagnostics() {
    log "diagnostics:"
    if [ "$OURS" = 1 ]; then
        for f in "$WORK"/log/*; do # *.log, and the daemons' own output (*.out: errors before logging)
            [ -s "$f" ] && { echo "--- tail $f"; tail -n 25 "$f"; }
        done
    fi
    echo "--- sinfo -N -l"
    timeout 10 sinfo -N -l 2>&1 || true
    echo "--- squeue"
    timeout 10 squeue 2>&1 || true
    for f in "${SWEEP:-$WORK/none}"/.submitit/*/*_log.err; do
        [ -s "$f" ] && { echo "--- tail $f"; tail -n 15 "$f"; }
    done
    return 0
}

cancel_sweep_jobs() { # on failure: the jobs this sweep submitted (their ids name the submitit folders)
    local ids
    ids=$(ls "${SWEEP:-$WORK/none}/.submitit" 2>/dev/null | sed 's/_.*//' | sort -u | tr '\n' ' ')
    [ -z "$ids" ] || timeout 10 scancel --quiet $ids 2>/dev/null || true
}

stop_ours() {
    [ "$OURS" = 1 ] || return 0
    # slurmstepd outlives slurmd: cancel our cluster's jobs first and wait for them to go
    if timeout 10 squeue -h -o %A 2>/dev/null | grep -q .; then
        timeout 10 scancel --quiet --user="$(id -un)" 2>/dev/null || true
        for _ in $(seq 20); do
            timeout 10 squeue -h -o %A 2>/dev/null | grep -q . || break
            sleep 1
        done
    fi
    local i
    for ((i = ${#PIDS[@]} - 1; i >= 0; i--)); do # slurmd, slurmctld, munged
        stop_pid "${PIDS[i]}"
    done
    log "stopped the cluster started here (pids ${PIDS[*]})"
}

cleanup() {
    local rc=$?
    trap - EXIT INT TERM
    if [ -n "$CHILD" ]; then # interrupted during a sweep: stop it (timeout passes TERM on), show it
        kill -TERM "$CHILD" 2>/dev/null || true
        wait "$CHILD" 2>/dev/null || true
        log "the sweep command was stopped; its output:"
        shown "$RUNNING_OUT"
    fi
    [ "$rc" = 0 ] || { diagnostics; cancel_sweep_jobs; }
    [ -n "$POLICY_RC" ] && rm -f "$POLICY_RC"
    stop_ours
    if [ "${KEEP:-0}" = 1 ]; then log "kept $WORK $SWEEP_RM"; else rm -rf "$WORK" "$SWEEP_RM" || true; fi
    if [ "$rc" = 0 ]; then log "PASS in $(($(date +%s) - T0)) s"; else log "FAILED (exit $rc)"; fi
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

[ -x "$CY" ] || fail "$CY not found: run make install first"

# ---------------------------------------------------------------------------------------------
# 1. a cluster: the one that answers, or our own
# ---------------------------------------------------------------------------------------------
sinfo_answers() { command -v sinfo >/dev/null && timeout 15 sinfo -h >/dev/null 2>&1; }

install_packages() {
    local missing=() p
    for p in "${PACKAGES[@]}"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
    done
    [ ${#missing[@]} = 0 ] && { log "packages ${PACKAGES[*]} already installed"; return 0; }
    [ "$(id -u)" = 0 ] || fail "not root: cannot install ${missing[*]} (apt-get install ${PACKAGES[*]})"
    command -v apt-get >/dev/null || fail "no apt-get: install ${PACKAGES[*]} yourself"
    if [ ! -e /usr/sbin/policy-rc.d ]; then # the packages' scripts must not start system daemons
        POLICY_RC=/usr/sbin/policy-rc.d
        printf '#!/bin/sh\nexit 101\n' >"$POLICY_RC"
        chmod 755 "$POLICY_RC"
    fi
    log "installing ${missing[*]} (apt-get update + install)"
    timeout 300 apt-get update -q >"$WORK/apt.log" 2>&1 || { tail -n 20 "$WORK/apt.log"; fail "apt-get update"; }
    DEBIAN_FRONTEND=noninteractive timeout 600 apt-get install -y -q --no-install-recommends \
        "${PACKAGES[@]}" >>"$WORK/apt.log" 2>&1 || { tail -n 30 "$WORK/apt.log"; fail "apt-get install"; }
    [ -n "$POLICY_RC" ] && rm -f "$POLICY_RC" && POLICY_RC=""
    log "installed"
}

free_ports() { # two TCP ports nobody listens on (a stale or real cluster keeps 6817/6818)
    "$PY" - <<'EOF'
import socket
socks = [socket.socket() for _ in range(2)]
for s in socks:
    s.bind(("127.0.0.1", 0))
print(*(s.getsockname()[1] for s in socks))
EOF
}

wait_for() { # wait_for SECONDS WHAT CMD...: poll CMD every 0.5 s
    local secs=$1 what=$2
    shift 2
    local end=$(($(date +%s) + secs))
    until "$@" >/dev/null 2>&1; do
        [ "$(date +%s)" -lt "$end" ] || fail "$what not ready after $secs s"
        sleep 0.5
    done
}

daemon_alive() { kill -0 "$1" 2>/dev/null || fail "$2 exited at start (see its log below)"; }

node_idle() {
    daemon_alive "${PIDS[2]}" slurmd
    [ "$(sinfo -h -N -n "$NODE" -o %T 2>/dev/null)" = idle ]
}

start_cluster() {
    [ "$(id -u)" = 0 ] || fail "no Slurm cluster answers and not root: cannot start one"
    mkdir -p "$WORK"/{key,run,log,ctld,spool}
    chmod 700 "$WORK/key"
    chmod 755 "$WORK/run"
    NODE=$(hostname -s)
    local hw ports
    hw=$(slurmd -C | head -n 1 | sed 's/^NodeName=[^ ]* //; s/ UpTime=.*//')
    ports=$(free_ports)
    # munge: a key and a socket of our own (a system munged, if any, is left alone)
    mungekey --create --keyfile="$WORK/key/munge.key" 2>/dev/null ||
        { dd if=/dev/urandom of="$WORK/key/munge.key" bs=1024 count=1 status=none && chmod 400 "$WORK/key/munge.key"; }
    munged -F --socket="$WORK/run/munge.sock" --key-file="$WORK/key/munge.key" \
        --log-file="$WORK/log/munged.log" --pid-file="$WORK/run/munged.pid" \
        --seed-file="$WORK/run/munged.seed" >"$WORK/log/munged.out" 2>&1 &
    PIDS+=($!)
    OURS=1
    echo "${PIDS[*]}" >"$WORK/daemons.pids"
    wait_for 15 munged bash -c "munge -n -S '$WORK/run/munge.sock' | unmunge -S '$WORK/run/munge.sock'"
    cat >"$WORK/slurm.conf" <<EOF
# written by tests/slurm/slurm_test.sh: a private single-node cluster, removed afterwards
ClusterName=cableyawtest
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=${ports% *}
SlurmdPort=${ports#* }
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$WORK/run/munge.sock
StateSaveLocation=$WORK/ctld
SlurmdSpoolDir=$WORK/spool
SlurmctldPidFile=$WORK/run/slurmctld.pid
SlurmdPidFile=$WORK/run/slurmd.pid
SlurmctldLogFile=$WORK/log/slurmctld.log
SlurmdLogFile=$WORK/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SchedulerType=sched/backfill
MpiDefault=none
SwitchType=switch/none
# no accounting: sacct answers "accounting storage is disabled" (submitit then warns, see README)
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
ReturnToService=2
NodeName=$NODE NodeAddr=127.0.0.1 $hw State=UNKNOWN
PartitionName=cableyawtest Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
    export SLURM_CONF=$WORK/slurm.conf
    slurmctld -D -f "$SLURM_CONF" >"$WORK/log/slurmctld.out" 2>&1 &
    PIDS+=($!)
    echo "${PIDS[*]}" >"$WORK/daemons.pids"
    wait_for 30 slurmctld bash -c "kill -0 ${PIDS[1]} && scontrol ping | grep -q UP"
    slurmd -D -f "$SLURM_CONF" >"$WORK/log/slurmd.out" 2>&1 &
    PIDS+=($!)
    echo "${PIDS[*]}" >"$WORK/daemons.pids"
    wait_for 60 "node $NODE (idle)" node_idle
    log "cluster up: node $NODE ($hw), ports $ports, SLURM_CONF=$SLURM_CONF"
}

if sinfo_answers; then
    log "using the Slurm cluster that answers (sinfo): $(sinfo -h -o '%P %a %D %T' | head -n 3 | tr '\n' ';')"
    # compute nodes must see the sweep folder: use the repository's outputs/, not this machine's /tmp
    SWEEP=$ROOT/outputs/multirun/slurm_test_$(basename "$WORK")
    SWEEP_RM=$SWEEP
else
    install_packages
    start_cluster
    SWEEP=$WORK/sweep
fi

# ---------------------------------------------------------------------------------------------
# 2. the sweep, 3. its resumption
# ---------------------------------------------------------------------------------------------
ARGS=(run -m controller=gc,dygc gains.ky=0.3,0.6 sim.t_end=5 hydra/launcher=slurm
    "hydra.sweep.dir=$SWEEP")
NJOBS=4

shown() { grep -Ev "$SACCT" "$1" | sed 's/^/    /' || true; }

sweep() { # sweep NAME: run the sweep command, show its output without the known sacct warnings
    local out=$WORK/$1.out rc=0 n
    log "$1: cable-yaw ${ARGS[*]}"
    # in the background: `wait` returns on INT/TERM, a foreground command would delay the trap
    (cd "$ROOT" && exec timeout -k 10 "$SWEEP_TIMEOUT_S" "$CY" "${ARGS[@]}") >"$out" 2>&1 &
    CHILD=$! RUNNING_OUT=$out
    echo "$CHILD" >"$WORK/sweep.pid"
    wait "$CHILD" || rc=$?
    CHILD="" RUNNING_OUT=""
    shown "$out"
    n=$(grep -Ec "$SACCT" "$out" || true)
    [ "$n" = 0 ] || log "($n lines of submitit's 'Bypassing sacct error' warning hidden: sacct needs" \
        "Slurm's accounting database, which this cluster has not; submitit then follows each job" \
        "through its result file)"
    [ "$rc" != 124 ] || fail "$1: no result after $SWEEP_TIMEOUT_S s"
    [ "$rc" = 0 ] || fail "$1: cable-yaw exited $rc"
}

check() { timeout 120 "$PY" "$CHECK" "$@"; }

sweep first
check logs "$SWEEP" "$NJOBS"
report=$(cd "$ROOT" && timeout 120 "$CY" sweep-report "$SWEEP") || fail "sweep-report exited $?"
echo "$report" | sed 's/^/    /'
echo "$report" | grep -q "^$NJOBS jobs ($NJOBS completed)" || fail "sweep-report: expected $NJOBS completed jobs"
check report "$SWEEP" "$NJOBS"

check snapshot "$SWEEP" >"$WORK/before.json"
sweep resume
check resumed "$SWEEP" "$NJOBS" "$WORK/before.json"

#!/usr/bin/env bash
# The Slurm recipe of docs/cluster.md, end to end on a real one-node Slurm.
#
# Installs Debian's slurm-wlm and munge when they are missing (root only), starts munged,
# slurmctld and slurmd with a generated slurm.conf under a fresh directory, submits the
# documented array.sh and merge.sh as written (with a short time limit, so that the tasks are
# signalled early, checkpoint, requeue themselves and resume), and checks that:
#   - at least one task was requeued and resumed (Restarts >= 1, the SIGTERM in its log);
#   - every archive is complete and byte for byte the archive of an uninterrupted run of its
#     seed (except the elapsed time);
#   - the merged front is complete and re-verifies (every point re-evaluated, none dropped or
#     corrected);
#   - the waves recipe works as documented (slurm-waves.sh, run beside the array).
# The daemons it started are stopped by their pids on every exit.
#
# Usage: tests/cluster/slurm.sh [COOPNAV_BINARY]   (default: the test suite's target/debug/coopnav)
set -euo pipefail
# shellcheck source=common.sh
source "$(dirname "$0")/common.sh"
# shellcheck source=slurm-waves.sh
source "$(dirname "$0")/slurm-waves.sh"

tasks=2
# About 2 CPU minutes per task, longer than the first life a task gets before its early signal.
inner_iterations=${INNER_ITERATIONS:-10000}
time_limit=00:03:00
signal=B:TERM@90

stop_daemons() {
    local pidfile pid
    for pidfile in "$work/slurmd.pid" "$work/slurmctld.pid" "$work/munge/pid"; do
        [ -s "$pidfile" ] || continue
        pid=$(cat "$pidfile")
        kill "$pid" 2>/dev/null || continue
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    done
}

on_exit() {
    local status=$?
    stop_daemons
    if [ "$status" -ne 0 ]; then
        say "logs kept in $work"
        tail -n 20 "$work"/slurmctld.log "$work"/submit/logs/* "$work"/waves-submit/logs/* \
            2>/dev/null || true
    else
        rm -rf "$work"
    fi
}

start_cluster() {
    local host
    host=$(hostname -s)
    mkdir -p "$work/munge" "$work/state" "$work/spool"
    chown munge:munge "$work/munge"
    runuser -u munge -- /usr/sbin/munged --socket="$work/munge/sock" \
        --pid-file="$work/munge/pid" --log-file="$work/munge/log" --seed-file="$work/munge/seed"
    # Ports beside Slurm's defaults (6817/6818), so that a Slurm already on the machine is left
    # alone.
    cat >"$work/slurm.conf" <<CONF
ClusterName=coopnavtest
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
AuthInfo=socket=$work/munge/sock
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MinJobAge=3600
# A job whose dependency failed is cancelled, and so every job after it: a failed wave ends
# the test at once instead of leaving the rest of the chain pending.
DependencyParameters=kill_invalid_depend
MpiDefault=none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
    export SLURM_CONF="$work/slurm.conf"
    if (exec 3<>/dev/tcp/127.0.0.1/16817) 2>/dev/null; then
        fail "port 16817 is in use: another test cluster is running"
    fi
    slurmctld
    slurmd
    for _ in $(seq 100); do
        sinfo --noheader --states=idle 2>/dev/null | grep -q idle && return
        sleep 0.2
    done
    fail "the node did not come up (see $work/slurmctld.log)"
}

# Prints the state of a job (or array task) as `scontrol show job` gives it.
job_field() { scontrol show job "$1" 2>/dev/null | tr ' ' '\n' | sed -n "s/^$2=//p" | head -n1; }

wait_for_job() {
    local job=$1 limit=$2 state
    for _ in $(seq "$limit"); do
        state=$(job_field "$job" JobState)
        case "$state" in
            COMPLETED) return 0 ;;
            FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY)
                fail "job $job ended $state" ;;
        esac
        [ "$(job_field "$job" Reason)" = DependencyNeverSatisfied ] \
            && fail "job $job waits for a job that failed"
        sleep 1
    done
    fail "job $job did not finish in $limit s (state ${state:-unknown})"
}

main() {
    need slurmctld slurm-wlm munge
    need munged munge
    local bin
    bin=$(coopnav_binary "$@")
    work=$(mktemp -d /tmp/coopnav-slurm.XXXXXX)
    chmod 755 "$work"
    trap on_exit EXIT
    start_cluster

    local submit="$work/submit" runs="$work/runs" scen="$work/long.toml"
    mkdir -p "$submit/logs"
    long_scenario "$scen" "$inner_iterations"
    "$here/doc-block.sh" "$repo/docs/cluster.md" "Slurm job array" 1 >"$submit/array.sh"
    "$here/doc-block.sh" "$repo/docs/cluster.md" "Slurm job array" 2 >"$submit/merge.sh"

    export PATH="$(dirname "$bin"):$PATH" SCEN="$scen" DIR="$runs"
    local array merge
    array=$(cd "$submit" && sbatch --parsable --array=1-"$tasks" --cpus-per-task=1 \
        --time="$time_limit" --signal="$signal" array.sh)
    merge=$(cd "$submit" && sbatch --parsable --dependency=afterok:"$array" merge.sh)
    say "array job $array ($tasks tasks, --time=$time_limit --signal=$signal), merge job $merge"
    reference_runs "$bin" "$scen" "$tasks" "$work/reference"
    # The waves run on the node's free CPUs while the array's tasks wait to be requeued.
    local waves_merge
    waves_merge=$(submit_waves)
    say "waves: $waves waves of $waves_tasks tasks, the last merge is job $waves_merge"

    wait_for_job "$merge" 1800
    wait_for_job "$waves_merge" 600
    wait

    local restarts=0 n seed
    for seed in $(seq "$tasks"); do
        n=$(job_field "${array}_$seed" Restarts)
        say "task $seed: Restarts=$n"
        restarts=$((restarts + n))
    done
    [ "$restarts" -ge 1 ] || fail "no task was requeued: the early signal never came"
    grep -l "interrupted by SIGTERM" "$submit"/logs/*.log >/dev/null \
        || fail "no log shows the early SIGTERM"
    check_archives "$runs" "$tasks" "$work/reference" "$scen" "$bin"
    check_waves
    say "passed: $restarts requeue(s), $tasks archives equal to uninterrupted runs, front re-verified"
    say "passed: $waves waves chained by afterok, every archive complete, fronts not worse"
}

main "$@"

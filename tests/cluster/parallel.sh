#!/usr/bin/env bash
# The GNU parallel recipe of docs/cluster.md, end to end over local "hosts" (`2/:`).
#
# Installs Debian's parallel when it is missing (root only), runs the documented parallel
# block as written on 3 seeds, stops one run with SIGTERM in the middle (as a lost host or a
# pre-emption would), runs the same block again, runs the documented merge, and checks that
# every archive is complete and byte for byte the archive of an uninterrupted run of its seed,
# and that the merged front re-verifies.
#
# Usage: tests/cluster/parallel.sh [COOPNAV_BINARY]   (default: the test suite's binary)
set -euo pipefail
# shellcheck source=common.sh
source "$(dirname "$0")/common.sh"

seeds=3
inner_iterations=${INNER_ITERATIONS:-3000}   # about 35 CPU seconds per seed

# Waits until the run checkpointing to $1 has run a few seconds, then stops it with SIGTERM.
stop_one_run() {
    local ckpt=$1 pid
    for _ in $(seq 600); do
        pid=$(pgrep -f -- "--checkpoint $ckpt" || true)
        if [ -n "$pid" ]; then
            sleep 8
            kill -TERM "$pid" || fail "the run of $ckpt ended before it could be stopped"
            return
        fi
        sleep 0.2
    done
    fail "the run of $ckpt never started"
}

main() {
    need parallel parallel
    local bin
    bin=$(coopnav_binary "$@")
    work=$(mktemp -d /tmp/coopnav-parallel.XXXXXX)
    trap 'status=$?; [ $status -eq 0 ] && rm -rf "$work" || say "kept $work"' EXIT
    local runs="$work/runs" scen="$work/long.toml"
    long_scenario "$scen" "$inner_iterations"
    "$here/doc-block.sh" "$repo/docs/cluster.md" "GNU parallel over SSH hosts" 1 >"$work/runs.sh"
    "$here/doc-block.sh" "$repo/docs/cluster.md" "GNU parallel over SSH hosts" 2 >"$work/merge.sh"
    printf '2/:\n' >"$work/hosts.txt"

    export PATH="$(dirname "$bin"):$PATH" SCEN="$scen" DIR="$runs" SEEDS="$seeds"
    local status=0
    (cd "$work" && bash runs.sh >"$work/first.log" 2>&1) &
    local first=$!
    stop_one_run "$runs/seed-1.ckpt"
    wait "$first" || status=$?
    [ "$status" -eq 1 ] || fail "the first pass should fail on one seed, it exited $status"
    grep -q "interrupted by SIGTERM" "$work/first.log" || fail "no run reported the SIGTERM"
    reference_runs "$bin" "$scen" "$seeds" "$work/reference"
    (cd "$work" && bash runs.sh >"$work/second.log" 2>&1) || fail "the second pass failed"
    (cd "$work" && bash merge.sh >"$work/merge.log" 2>&1) || fail "the merge failed"
    wait
    check_archives "$runs" "$seeds" "$work/reference" "$scen" "$bin"
    say "passed: 1 run stopped and resumed, $seeds archives equal to uninterrupted runs, front re-verified"
}

main "$@"

#!/usr/bin/env bash
# Waves of `run --from` against independent runs on split-20uav (docs/performance.md#waves).
#
# usage: benches/waves.sh [BIN] [DIR]   (BIN: a release coopnav, default target/release/coopnav;
#                                        DIR: where the archives go, default waves-out)
# JOBS=K runs K tasks at once (default 2); LONG=1 also runs the cold 4x-budget run;
# SCENARIO=NAME another shipped scenario (default split-20uav), B=K its quarter budget (default
# 25, a quarter of 100 candidates per level).
#
# B is a quarter of the scenario's budget: a copy of the scenario with inner_iterations = 25
# (the default is 100), the same fingerprint, so every archive merges with every other and
# every merge uses the same reference point. Every run is `--effort schedule`, so that B and
# 4B are the candidates per level as written (the default effort would raise each schedule up
# to 4 times, docs/model.md#effort). Each task runs on one thread (--threads 1); the archives
# do not depend on it.
# - independent: seeds 1 to 12 of budget B, merged (ind.toml).
# - waves: wave 1 is seeds 1 to 4 (the independent runs of those seeds), merged (w1.toml);
#   wave 2 is seeds 5 to 8 --from w1.toml, merged (w2.toml); wave 3 seeds 9 to 12 --from
#   w2.toml, merged (w3.toml). Same seeds, same budget per task as the independent runs.
# - 4x: one run of budget 4B (the scenario as shipped) --from w1.toml, seed 5, merged alone
#   (long.toml): what wave 2 gives against one task with the wave's whole budget.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=$(realpath "${1:-$root/target/release/coopnav}")
dir=${2:-waves-out}
jobs=${JOBS:-2}
scen="$root/scenarios/${SCENARIO:-split-20uav}.toml"
b=${B:-25}
mkdir -p "$dir"
cd "$dir"
if grep -q '^inner_iterations = ' "$scen"; then
    sed "s/^inner_iterations = .*/inner_iterations = $b/" "$scen" > split-b.toml
else
    sed "s/^\[optimizer\]$/[optimizer]\ninner_iterations = $b/" "$scen" > split-b.toml
fi
grep -q "^inner_iterations = $b$" split-b.toml

# task SEED OUT [FROM]: one run of budget B.
task() {
    "$bin" run --scenario split-b.toml --effort schedule --seed "$1" --out "$2" --threads 1 \
        --force \
        ${3:+--from "$3"} > /dev/null 2> "$2.log"
}
# tasks FIRST LAST PREFIX [FROM]: seeds FIRST to LAST, JOBS at a time.
tasks() {
    export -f task
    export bin
    seq "$1" "$2" | xargs -P "$jobs" -I{} bash -c "task {} $3-{}.toml ${4:-}"
}
# merge OUT INPUTS...: the merged front; prints its hypervolume.
merge() {
    local out=$1
    shift
    "$bin" merge --scenario split-b.toml --out "$out" --force "$@" > "$out.log"
    printf '%-10s %s\n' "$out" "$(grep '^hypervolume' "$out")"
}
# evaluations FILES...: the evaluations of the runs, summed.
evaluations() {
    grep -h '^evaluations' "$@" | awk '{ s += $3 } END { print s }'
}

# The 4x run goes beside the tasks of wave 2, so that both comparisons end together.
long() {
    "$bin" run --scenario "$scen" --effort schedule --seed 5 --from w1.toml \
        --out long-5.toml --threads 1 --force > /dev/null 2> long-5.toml.log
}
tasks 1 4 ind
merge w1.toml ind-{1..4}.toml
long &
long_pid=$!
tasks 5 8 w2 w1.toml
merge w2.toml w2-{5..8}.toml
tasks 9 12 w3 w2.toml
merge w3.toml w3-{9..12}.toml
tasks 5 12 ind
merge ind.toml ind-{1..12}.toml
wait "$long_pid"
merge long.toml long-5.toml
if [ "${LONG:-0}" = 1 ]; then
    "$bin" run --scenario "$scen" --effort schedule --seed 1 --out cold-1.toml \
        --threads 1 --force > /dev/null 2> cold-1.toml.log
    merge cold.toml cold-1.toml
fi
echo "evaluations: independent $(evaluations ind-{1..12}.toml)," \
    "waves $(evaluations ind-{1..4}.toml w2-*.toml w3-*.toml)," \
    "wave 2 $(evaluations w2-*.toml), 4x $(evaluations long-5.toml)"

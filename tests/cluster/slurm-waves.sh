# The waves recipe of docs/cluster.md#waves on the test cluster of slurm.sh (sourced by it).
#
# wave.sh, wave-merge.sh and the chain of three waves are taken from the page as written; the
# chain runs with an `sbatch` in front of Slurm's that gives wave.sh's arrays 2 tasks of one
# CPU (the only options it changes), on a short schedule of the paper scenario. The checks:
#   - every task of every wave ends with a complete archive, and those of waves 2 and 3 name
#     the front they started from (`from`, the merge of the wave before);
#   - every wave's merge is complete, and the last one re-verifies (every point re-evaluated,
#     none dropped or corrected);
#   - each wave's front has at least the hypervolume of the one before (a task's archive keeps
#     its input front's points or better).

waves_tasks=2
waves=3
# About 6,000 candidates a task: seconds, even in a debug build.
waves_inner_iterations=10

# Submits the documented chain of waves (in the background of the test cluster's queue) and
# prints the job id of the last wave's merge.
submit_waves() {
    local submit="$work/waves-submit" scen="$work/waves.toml"
    mkdir -p "$submit/shim"
    long_scenario "$scen" "$waves_inner_iterations"
    "$here/doc-block.sh" "$repo/docs/cluster.md" "Waves" 1 >"$submit/wave.sh"
    "$here/doc-block.sh" "$repo/docs/cluster.md" "Waves" 2 >"$submit/wave-merge.sh"
    "$here/doc-block.sh" "$repo/docs/cluster.md" "Waves" 3 >"$submit/chain.sh"
    grep -q 'for wave in 1 2 3; do' "$submit/chain.sh" || fail "the chain is not of 3 waves"
    local sbatch
    sbatch=$(command -v sbatch)
    cat >"$submit/shim/sbatch" <<SHIM
#!/bin/bash
# wave.sh's arrays with $waves_tasks tasks of one CPU; every other submission as given.
for a in "\$@"; do
    [ "\$a" = wave.sh ] && exec "$sbatch" --array=1-$waves_tasks --cpus-per-task=1 "\$@"
done
exec "$sbatch" "\$@"
SHIM
    chmod +x "$submit/shim/sbatch"
    # The chain's last `merge` is the job id of the last wave's merge.
    (cd "$submit" && PATH="$submit/shim:$PATH" SCEN="$scen" DIR="$work/waves" \
        bash -c '. ./chain.sh && printf "%s\n" "$merge"' 2>"$submit/chain.log") \
        || fail "the chain of waves was not submitted: $(cat "$submit/chain.log")"
}

# `hypervolume` of archive $1's [run] table.
hypervolume_of() { sed -n 's/^hypervolume = //p' "$1" | head -n1; }

# Checks the waves' archives and fronts (after the last merge ended).
check_waves() {
    local dir="$work/waves" scen="$work/waves.toml" wave task f previous=0 hv
    for wave in $(seq "$waves"); do
        # A seed of its own for every task of every wave: 1 and 2, then 3 and 4, 5 and 6.
        [ "$(find "$dir/wave-$wave" -name 'seed-*.toml' | wc -l)" -eq "$waves_tasks" ] \
            || fail "wave $wave does not have $waves_tasks archives"
        for task in $(seq "$waves_tasks"); do
            f="$dir/wave-$wave/seed-$(((wave - 1) * waves_tasks + task)).toml"
            [ -f "$f" ] || fail "$f is missing"
            grep -q '^complete = true$' "$f" || fail "$f is not complete"
            if [ "$wave" -gt 1 ]; then
                grep -qx "from = \"$dir/front-$((wave - 1)).toml\"" "$f" \
                    || fail "$f does not name front-$((wave - 1)).toml as its start"
            fi
        done
        grep -q '^complete = true$' "$dir/front-$wave.toml" || fail "front-$wave is not complete"
        hv=$(hypervolume_of "$dir/front-$wave.toml")
        say "wave $wave: front hypervolume $hv"
        awk -v a="$hv" -v b="$previous" 'BEGIN { exit !(a + 0 >= b + 0) }' \
            || fail "front-$wave has less hypervolume ($hv) than the wave before ($previous)"
        previous=$hv
    done
    check_front "$dir/front-$waves.toml" "$scen" "$bin"
}

# Shared by the cluster tests (sourced): messages, the binary, the checks on archives.

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
here="$repo/tests/cluster"

say() { printf '%s: %s\n' "$(basename "$0")" "$*" >&2; }  # stderr: $(...) keeps only results
fail() { say "FAILED: $*"; exit 1; }

# Installs Debian packages that are missing (root only); $1 the command that proves them
# present, the rest the packages.
need() {
    local probe=$1
    shift
    command -v "$probe" >/dev/null && return
    [ "$(id -u)" -eq 0 ] || fail "$* missing and this is not root"
    say "installing Debian's $*"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@" >/dev/null
}

# The coopnav binary: $1 when given, else the test suite's (a no-op build after `cargo test`).
coopnav_binary() {
    if [ $# -ge 1 ]; then
        printf '%s\n' "$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
    else
        (cd "$repo" && cargo test --no-run --quiet)
        printf '%s\n' "$repo/target/debug/coopnav"
    fi
}

# The paper scenario with a longer schedule, so that a run lasts long enough to be stopped.
long_scenario() {
    sed "s/^inner_iterations = .*/inner_iterations = $2/" "$repo/scenarios/paper-3uav.toml" >"$1"
    grep -q "^inner_iterations = $2$" "$1" || fail "no inner_iterations key in paper-3uav.toml"
}

# The archive without its elapsed time, to compare runs of one seed.
comparable() { grep -v '^elapsed_s = ' "$1"; }

# Checks that $1/seed-N.toml (N = 1..$2) are complete and equal to $3/seed-N.toml, and that
# the merged front $1/front.toml is complete and re-verifies under scenario $4 with binary $5.
check_archives() {
    local runs=$1 count=$2 reference=$3 scen=$4 bin=$5 seed
    for seed in $(seq "$count"); do
        grep -q '^complete = true$' "$runs/seed-$seed.toml" || fail "seed $seed is not complete"
        diff <(comparable "$runs/seed-$seed.toml") <(comparable "$reference/seed-$seed.toml") \
            >/dev/null || fail "seed $seed differs from its uninterrupted run"
    done
    grep -q '^complete = true$' "$runs/front.toml" || fail "the merged front is not complete"
    check_front "$runs/front.toml" "$scen" "$bin"
}

# Checks that the merged front $1 re-verifies under scenario $2 with binary $3: merged again
# alone, every point is re-evaluated and none is dropped as infeasible or corrected.
check_front() {
    local front=$1 scen=$2 bin=$3 check
    check=$("$bin" merge "$front" --scenario "$scen" --out "$front.check.toml" --json)
    printf '%s\n' "$check" | grep -q '"infeasible":0,"corrected":0' \
        || fail "the merged front $front does not re-verify: $check"
}

# Starts the uninterrupted runs of seeds 1..$3 of scenario $2 into directory $4 (niced, in the
# background; `wait` for them).
reference_runs() {
    local bin=$1 scen=$2 count=$3 dir=$4 seed
    mkdir -p "$dir"
    for seed in $(seq "$count"); do
        nice -n 19 "$bin" run --scenario "$scen" --seed "$seed" --threads 1 \
            --out "$dir/seed-$seed.toml" >"$dir/seed-$seed.log" 2>&1 &
    done
}

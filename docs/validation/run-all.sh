#!/bin/sh
# Regenerates the measured tables of docs/validation.md: the fronts of default runs (paper
# scenario seeds 1-3, relay-6uav and wedge-5uav with their own seeds), each validated with 100
# Monte Carlo runs (seed 1) in closed loop (formation keeping) and open loop.
# Run from the repository root after `cargo build --release`.
set -e
B=${B:-./target/release/coopnav}
D=docs/validation
front() { # name scenario [seed]
  name=$1; scenario=$2; shift 2
  $B run --scenario $scenario "$@" --out $D/$name.toml --force --json > $D/$name-run.json
  for truth in formation-keeping open-loop; do
    /usr/bin/time -f "%e s wall, %U s user" -o $D/$name-$truth.time \
      $B simulate --scenario $scenario --archive $D/$name.toml --runs 100 --seed 1 \
        --truth $truth --json > $D/$name-$truth.json
  done
  # The plain EKF (no relinearisation), formation keeping.
  $B simulate --scenario $scenario --archive $D/$name.toml --runs 100 --seed 1 \
    --filter ekf --json > $D/$name-formation-keeping-ekf.json
}
front paper-1 scenarios/paper-3uav.toml --seed 1
front paper-2 scenarios/paper-3uav.toml --seed 2
front paper-3 scenarios/paper-3uav.toml --seed 3
front relay-6uav scenarios/relay-6uav.toml
front wedge-5uav scenarios/wedge-5uav.toml
python3 $D/summarize.py $D > $D/summary.md

#!/bin/sh
# The opt-in analysis gate `[analysis] min_separation` on relay-6uav (docs/validation.md,
# finding 5): for M = 2 and 3 m, a default run of the scenario with the key, then its front
# validated with 100 Monte Carlo runs (seed 1, formation keeping).
# Run from the repository root after `cargo build --release`.
set -e
B=${B:-./target/release/coopnav}
D=docs/validation
for m in ${MS:-2 3}; do
  n=relay-6uav-min-separation-$m
  $B run --scenario $D/$n.scenario.toml --out $D/$n.toml --force --json > $D/$n-run.json
  /usr/bin/time -f "%e s wall, %U s user" -o $D/$n-formation-keeping.time \
    $B simulate --scenario $D/$n.scenario.toml --archive $D/$n.toml --runs 100 --seed 1 \
      --json > $D/$n-formation-keeping.json
  $B simulate --scenario $D/$n.scenario.toml --archive $D/$n.toml --runs 100 --seed 1 \
    --filter ekf --json > $D/$n-formation-keeping-ekf.json
done
# The gate with a margin of 0.85 on the ratio (every requirement scaled by 0.85), its front
# validated against the unscaled requirements (the 2 m scenario).
n=relay-6uav-min-separation-2-requirements-0.85
$B run --scenario $D/$n.scenario.toml --out $D/$n.toml --force --json > $D/$n-run.json
/usr/bin/time -f "%e s wall, %U s user" -o $D/$n-formation-keeping.time \
  $B simulate --scenario $D/relay-6uav-min-separation-2.scenario.toml --archive $D/$n.toml \
    --runs 100 --seed 1 --json > $D/$n-formation-keeping.json

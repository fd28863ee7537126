#!/bin/sh
# Regenerates the archives, summaries and pictures of docs/paper-reproduction.md.
# Run from the repository root after `cargo build --release`.
set -e
B=./target/release/coopnav
D=docs/reproduction
for nb in adaptive paper; do
  for seed in 1 2 3 4 5; do
    /usr/bin/time -f "%e" -o $D/$nb-$seed.time \
      $B run --scenario scenarios/paper-3uav.toml --seed $seed --neighbourhood $nb --chains 1 \
        --out $D/$nb-$seed.toml --force --json > $D/$nb-$seed.json
  done
done
$B plot --archive $D/adaptive-1.toml --scenario scenarios/paper-3uav.toml --out docs/figures/adaptive-1
$B plot --archive $D/paper-1.toml --scenario scenarios/paper-3uav.toml --out docs/figures/paper-1

"""What calling ``Scenario.evaluate`` from Python costs over the same cold evaluation in Rust
(docs/python.md, "Overhead"; docs/performance.md, "From Python").

    python python/examples/evaluate_overhead.py [COOPNAV_BINARY]   # default target/release/coopnav

Every side evaluates the 7 designs of benches/designs/paper-3uav/ in turn, each from empty
caches, for 2 s, the three sides interleaved, nine times; prints each repeat's rates and the
median of the repeats' paired differences (a shared, noisy machine moves all three sides of a
repeat together, so the paired difference is steadier than the difference of medians):
- *bench*: ``coopnav bench`` (one thread), the analysis alone;
- *rust*: the same analysis and its ``evaluate --json`` value (flight-risk keys included),
  built in Rust in the extension, no Python in the loop (``Scenario._rust_evaluate_rate``);
- *python*: ``scenario.evaluate(design)`` from Python, the dict of ``evaluate --json``.
"""

import pathlib
import re
import statistics
import subprocess
import sys
import time

import coopnav

ROOT = pathlib.Path(__file__).resolve().parents[2]
SECONDS = 2.0
REPEATS = 9


def rust_rate(binary, scenario, designs):
    out = subprocess.run(
        [binary, "bench", "--scenario", scenario, "--designs", *designs, "--seconds", str(SECONDS)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return float(re.search(r"evaluations/s: ([0-9.]+)", out).group(1))


def python_rate(scenario, designs):
    count = 0
    start = time.perf_counter()
    while time.perf_counter() - start < SECONDS:
        for d in designs:
            scenario.evaluate(d)
        count += len(designs)
    return count / (time.perf_counter() - start)


def main(binary):
    path = ROOT / "scenarios" / "paper-3uav.toml"
    files = sorted((ROOT / "benches" / "designs" / "paper-3uav").glob("*.toml"))
    scenario = coopnav.Scenario.load(path)
    designs = [coopnav.Design.load(scenario, f) for f in files]
    rows = []
    for _ in range(REPEATS):
        row = (
            rust_rate(binary, str(path), [str(f) for f in files]),
            scenario._rust_evaluate_rate(designs, SECONDS),
            python_rate(scenario, designs),
        )
        rows.append(row)
        print("bench %.1f  rust %.1f  python %.1f evaluations/s" % row, flush=True)
    for k, base in ((1, "rust"), (0, "bench")):
        extra = statistics.median(100 * (r[k] / r[2] - 1) for r in rows)
        print(f"python over {base}: {extra:+.1f} % time per evaluation (median of paired repeats)")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "target" / "release" / "coopnav"))

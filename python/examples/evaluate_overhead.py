"""What calling ``Scenario.evaluate`` from Python costs over the same cold evaluation in Rust
(docs/python.md, "Overhead"; docs/performance.md, "From Python").

    python python/examples/evaluate_overhead.py [COOPNAV_BINARY]   # default target/release/coopnav

Both sides evaluate the 7 designs of benches/designs/paper-3uav/ in turn, each from empty
caches, for 2 s, three times: Rust through ``coopnav bench`` (one thread), Python through
``scenario.evaluate(design)`` (the dict of ``evaluate --json``, flight-risk keys included).
Prints the median rates and the overhead.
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
REPEATS = 3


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
    rust, python = [], []
    for _ in range(REPEATS):
        rust.append(rust_rate(binary, str(path), [str(f) for f in files]))
        python.append(python_rate(scenario, designs))
    r, p = statistics.median(rust), statistics.median(python)
    print(f"rust   evaluations/s: {r:.1f}  (runs {', '.join(f'{x:.1f}' for x in rust)})")
    print(f"python evaluations/s: {p:.1f}  (runs {', '.join(f'{x:.1f}' for x in python)})")
    print(f"overhead: {100 * (r / p - 1):+.1f} % time per evaluation")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "target" / "release" / "coopnav"))

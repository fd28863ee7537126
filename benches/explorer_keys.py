#!/usr/bin/env python3
"""Explorer responsiveness while the optimizer anneals, measured from outside in tmux at 80x24.

Counts distinct screens over 10 s (polled every 10 ms), then sends j/k 30 times, 0.3 s apart,
and times each key until the archive table's selection marker moves (tmux and the polling
included). A key whose marker does not move within 2 s counts as 2000 ms.

Usage: python3 benches/explorer_keys.py target/release/coopnav tui --scenario scenarios/grid-12uav.toml
"""
import statistics
import subprocess
import sys
import time

SESSION = "coopnav-keys"
MARKER = "\u25b6"


def tmux(*args):
    return subprocess.run(["tmux", *args], capture_output=True, text=True).stdout


def screen():
    return tmux("capture-pane", "-p", "-t", SESSION)


def marker_row():
    return next((i for i, line in enumerate(screen().splitlines()) if MARKER in line), None)


def main():
    subprocess.run(["tmux", "kill-session", "-t", SESSION], capture_output=True)
    tmux("new-session", "-d", "-s", SESSION, "-x", "80", "-y", "24", " ".join(sys.argv[1:]))
    deadline = time.time() + 60
    while time.time() < deadline and marker_row() is None:
        time.sleep(0.2)
    changes, last, start = 0, None, time.time()
    while time.time() - start < 10:
        now = screen()
        if now != last:
            changes, last = changes + 1, now
        time.sleep(0.01)
    latencies = []
    for key in ["j", "k"] * 15:
        before = marker_row()
        t0 = time.perf_counter()
        tmux("send-keys", "-t", SESSION, key)
        while marker_row() == before and time.perf_counter() - t0 < 2:
            pass
        latencies.append((time.perf_counter() - t0) * 1000)
        time.sleep(0.3)
    tmux("send-keys", "-t", SESSION, "q")
    time.sleep(0.5)
    subprocess.run(["tmux", "kill-session", "-t", SESSION], capture_output=True)
    latencies.sort()
    print("screen changes per second while annealing: %.1f" % (changes / 10))
    print(
        "keys %d: median %.1f ms, p90 %.1f ms, max %.1f ms"
        % (len(latencies), statistics.median(latencies), latencies[int(0.9 * len(latencies)) - 1], latencies[-1])
    )


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Explorer responsiveness while the optimizer anneals, measured from outside in tmux at 80x24.

Counts distinct screens over 10 s (polled every 10 ms), then times two kinds of key, 30 of each,
0.3 s apart (tmux and the polling included); a key whose effect does not show within 2 s counts
as 2000 ms:
- j/k: until the selection marker of the archive table is on another row or on another design
  (the design number after the marker). Watching the row alone is not enough: while the run
  goes on, the selected design can leave the archive (the explorer then selects the nearest and
  says so), and the marker can land back on its old row although the key was answered.
- Tab: until the highlighted tab of the right pane changes. Only a key changes it, so this is
  the event loop's latency with nothing of the archive in it.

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
    """Row of the selection marker and the design number after it (None before the table)."""
    for i, line in enumerate(screen().splitlines()):
        if MARKER in line:
            k = line.index(MARKER) + 1
            return i, line[k : k + 5].split(" ")[0]
    return None


def tab_row():
    """The tab bar of the right pane (its highlighted tab is in brackets)."""
    lines = screen().splitlines()
    line = lines[1] if len(lines) > 1 else ""
    return line[line.find("Tab") :] if "Tab" in line else None


def time_keys(keys, watch):
    latencies = []
    for key in keys:
        before = watch()
        t0 = time.perf_counter()
        tmux("send-keys", "-t", SESSION, key)
        while watch() == before and time.perf_counter() - t0 < 2:
            pass
        latencies.append((time.perf_counter() - t0) * 1000)
        time.sleep(0.3)
    return sorted(latencies)


def report(name, latencies):
    print(
        "%s %d: median %.1f ms, p90 %.1f ms, max %.1f ms"
        % (name, len(latencies), statistics.median(latencies), latencies[int(0.9 * len(latencies)) - 1], latencies[-1])
    )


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
    selection = time_keys(["j", "k"] * 15, marker_row)
    tabs = time_keys(["Tab"] * 30, tab_row)
    tmux("send-keys", "-t", SESSION, "q")
    time.sleep(0.5)
    subprocess.run(["tmux", "kill-session", "-t", SESSION], capture_output=True)
    print("screen changes per second while annealing: %.1f" % (changes / 10))
    report("keys j/k", selection)
    report("keys Tab", tabs)


if __name__ == "__main__":
    main()

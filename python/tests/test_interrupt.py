"""Ctrl+C stops a run or a simulation cleanly: KeyboardInterrupt, promptly."""

import signal
import subprocess
import sys
import threading
import time
import _thread

import pytest

import coopnav
from conftest import ROOT

CHILD = """
import sys, time, coopnav
scenario = coopnav.Scenario.load(sys.argv[1])
print("started", flush=True)
try:
    coopnav.run(scenario, seed=1)
except KeyboardInterrupt:
    print("interrupted", flush=True)
    sys.exit(3)
print("finished", flush=True)
"""


def test_sigint_stops_a_run_with_keyboard_interrupt():
    # split-20uav's run takes about four minutes on two cores.
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(ROOT / "scenarios/split-20uav.toml")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert child.stdout.readline() == "started\n"
    time.sleep(2)
    child.send_signal(signal.SIGINT)
    sent = time.monotonic()
    try:
        out, err = child.communicate(timeout=45)
    finally:
        child.kill()
    assert child.returncode == 3, err
    assert out == "interrupted\n"
    # Far sooner than the run would have ended.
    assert time.monotonic() - sent < 30


def test_an_interrupt_stops_a_simulation():
    scenario = coopnav.Scenario.load(ROOT / "scenarios/grid-12uav.toml")
    timer = threading.Timer(1.0, _thread.interrupt_main)
    timer.start()
    start = time.monotonic()
    try:
        with pytest.raises(KeyboardInterrupt):
            coopnav.simulate(scenario, scenario.richest(), runs=10000, seed=1)
    finally:
        timer.cancel()
    assert time.monotonic() - start < 30
    # The scenario is usable afterwards.
    assert scenario.evaluate(scenario.richest())["feasible"]

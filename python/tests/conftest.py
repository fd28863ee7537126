"""Shared fixtures: the repository, and the coopnav CLI built by cargo, which every test
checks the bindings against."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def cli():
    """A function running the CLI (``COOPNAV_BIN``, or the debug binary cargo builds here:
    the same numbers as a release build, bit for bit) and returning the finished process."""
    binary = os.environ.get("COOPNAV_BIN")
    if binary is None:
        subprocess.run(
            ["cargo", "build", "--quiet", "--bin", "coopnav"], cwd=ROOT, check=True
        )
        binary = str(ROOT / "target" / "debug" / "coopnav")

    def run(*args, check=True):
        done = subprocess.run(
            [binary, *map(str, args)], cwd=ROOT, capture_output=True, text=True
        )
        if check and done.returncode != 0:
            raise AssertionError(f"coopnav {args} failed: {done.stderr}")
        return done

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    return lambda *args: json.loads(cli(*args).stdout)


def same(a, b, where="$"):
    """``a`` and ``b`` are the same JSON value: the same types, keys in the same order, and
    floats with the same bits."""
    assert type(a) is type(b), f"{where}: {type(a).__name__} vs {type(b).__name__}"
    if isinstance(a, dict):
        assert list(a) == list(b), f"{where}: keys {list(a)} vs {list(b)}"
        for k in a:
            same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), f"{where}: {len(a)} vs {len(b)} items"
        for k, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{where}[{k}]")
    elif isinstance(a, float):
        assert a.hex() == b.hex(), f"{where}: {a!r} vs {b!r}"
    else:
        assert a == b, f"{where}: {a!r} vs {b!r}"

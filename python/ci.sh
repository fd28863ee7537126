#!/usr/bin/env bash
# The Python bindings end to end, as a new user installs them: a fresh virtual environment
# under target/, the pinned tools from PyPI (wheels only), `pip install ./python` (maturin
# builds the extension in release mode), then the pytest suite, which checks the bindings
# against the CLI that cargo builds. See docs/python.md.
set -euo pipefail
cd "$(dirname "$0")/.."
venv="$PWD/target/python-venv"
python3 -m venv --clear "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check --only-binary=:all: \
    maturin==1.16.0 numpy==2.4.6 pymoo==0.6.2 pytest==9.2.0
# Without build isolation pip uses the pinned maturin of the environment (on its PATH).
PATH="$venv/bin:$PATH" "$venv/bin/pip" install --quiet --disable-pip-version-check \
    --no-build-isolation ./python
"$venv/bin/python" -m pytest python/tests -q -p no:cacheprovider

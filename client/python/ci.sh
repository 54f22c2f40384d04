#!/usr/bin/env bash
# The Python package's tests (docs/python.md), as a user installs it: a
# fresh virtual environment, `pip install ./client/python[test]` (maturin
# builds the extension; pip fetches numpy, pytest, ophyd-async, bluesky and
# websockets from PyPI), then pytest against the workspace's debug usmd and
# usmctl, which `cargo test --workspace` has built. test_foxglove.py drives
# `usmctl foxglove` (docs/foxglove.md) with its own protocol client.
set -euo pipefail
cd "$(dirname "$0")/../.."
started=$SECONDS
venv=target/python-ci-venv
python3 -m venv --clear "$venv"
# Unoptimised here: the same code, 45 s less compiling on 2 cores (2m22
# against 3m08 at the package's opt-level 1); a user's install optimises.
export CARGO_PROFILE_PYTHON_OPT_LEVEL=${CARGO_PROFILE_PYTHON_OPT_LEVEL:-0}
"$venv/bin/python" -m pip install -q --disable-pip-version-check "./client/python[test]"
installed=$((SECONDS - started))
# The daemons the tests start: built by `cargo test --workspace`; build
# them if this runs alone.
[ -x target/debug/usmd ] && [ -x target/debug/usmctl ] || cargo build -p usmd -p usmctl
cd client/python
USMD="$PWD/../../target/debug/usmd" USMCTL="$PWD/../../target/debug/usmctl" \
  "../../$venv/bin/python" -m pytest -q -p no:cacheprovider --timeout 120 tests
echo "client/python/ci.sh: OK (install ${installed} s, in all $((SECONDS - started)) s)"

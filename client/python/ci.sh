#!/usr/bin/env bash
# The Python package's tests (docs/python.md), as a user installs it: a
# fresh virtual environment, `pip install ./client/python[test]` (maturin
# builds the extension; pip fetches numpy, pytest, ophyd-async, bluesky and
# websockets from PyPI), then pytest against the workspace's debug usmd and
# usmctl, which `cargo test --workspace` has built. test_foxglove.py drives
# `usmctl foxglove` (docs/foxglove.md) with its own protocol client;
# test_remote.py reaches an axis through usm-gateway (docs/remote.md).
set -euo pipefail
cd "$(dirname "$0")/../.."
started=$SECONDS
venv=target/python-ci-venv
python3 -m venv --clear "$venv"
# Built in the dev profile that `cargo test --workspace` has just built,
# to reuse what of its compiled dependencies it can. Alone, usm-python
# resolves other features than the workspace for 16 crates (tokio's
# `signal` among them), so in a clean clone zenoh's subtree is compiled
# again: the install took 257 s in one clean clone and 339 s in a rerun
# of another; the package's own `python` profile at opt-level 0, which
# compiles everything, took 315 s in that clone just after (2 cores,
# 2026-12-17). About even; this one stays. A user's install optimises.
export MATURIN_PEP517_ARGS=${MATURIN_PEP517_ARGS:---profile dev}
"$venv/bin/python" -m pip install -q --disable-pip-version-check "./client/python[test]"
installed=$((SECONDS - started))
# The daemons the tests start: built by `cargo test --workspace`; build
# them if this runs alone.
[ -x target/debug/usmd ] && [ -x target/debug/usmctl ] && [ -x target/debug/usm-gateway ] \
  || cargo build -p usmd -p usmctl -p usm-gateway
cd client/python
USMD="$PWD/../../target/debug/usmd" USMCTL="$PWD/../../target/debug/usmctl" \
  USM_GATEWAY="$PWD/../../target/debug/usm-gateway" \
  "../../$venv/bin/python" -m pytest -q -p no:cacheprovider --timeout 120 tests
echo "client/python/ci.sh: OK (install ${installed} s, in all $((SECONDS - started)) s)"

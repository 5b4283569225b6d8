#!/usr/bin/env bash
# Create .venv (Python 3.11+) and install ilcrc from a hashed lock; idempotent.
#   bash scripts/bootstrap.sh            # the test lock: ilcrc, its runtime and its test tools (scripts/test.sh, CI)
#   bash scripts/bootstrap.sh runtime    # the runtime lock only: what the service needs (scripts/serve.sh)
# The locks (refreshed by scripts/lock.sh) pin every dependency, so a new machine and CI install what the last
# refresh chose, not whatever is newest that day. The test lock holds the runtime one: a .venv that has it
# needs nothing more to serve.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
current() {  # whether stamp $1 is newer than pyproject.toml and lock $2
  [ -f "$1" ] && [ ! pyproject.toml -nt "$1" ] && [ ! "$2" -nt "$1" ]
}
tests=.venv/.ilcrc-installed
runtime=.venv/.ilcrc-runtime-installed
if [ "${1:-}" = runtime ]; then
  lock=requirements.lock stamp=$runtime
  current "$tests" requirements-test.lock && stamp=$tests
else
  lock=requirements-test.lock stamp=$tests
fi
if ! current "$stamp" "$lock"; then
  .venv/bin/python -m pip install --quiet --upgrade pip
  .venv/bin/python -m pip install --quiet --require-hashes -r "$lock"
  .venv/bin/python -m pip install --quiet --no-deps -e .
  touch "$stamp"
fi
# numba's kernels compiled once here (tens of seconds the first time, cached beside the modules), so that no
# run, test or worker start pays it (ilcrc.engine.warm_up)
.venv/bin/python -m ilcrc.engine.warm_up

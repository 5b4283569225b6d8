#!/usr/bin/env bash
# Create .venv (Python 3.11+) and install ilcrc with its test extras from the hashed lock; idempotent.
# The lock (requirements-test.lock, refreshed by scripts/lock.sh) pins every dependency, so a new machine
# and CI install what the last refresh chose, not whatever is newest that day.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
stamp=.venv/.ilcrc-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ] || [ requirements-test.lock -nt "$stamp" ]; then
  .venv/bin/python -m pip install --quiet --upgrade pip
  .venv/bin/python -m pip install --quiet --require-hashes -r requirements-test.lock
  .venv/bin/python -m pip install --quiet --no-deps -e .
  touch "$stamp"
fi
# numba's kernels compiled once here (tens of seconds the first time, cached beside the modules), so that no
# run, test or worker start pays it (ilcrc.engine.warm_up)
.venv/bin/python -m ilcrc.engine.warm_up

#!/usr/bin/env bash
# The lint and type gate (configured in pyproject.toml): ruff's rules and format, mypy on backend/, the import
# layers (import-linter's contracts) and no import cycle in backend/ilcrc.
set -uo pipefail
cd "$(dirname "$0")/.."
status=0
.venv/bin/ruff check backend alembic bench tests scripts examples || status=1
.venv/bin/ruff format --check backend alembic bench tests scripts examples || { echo "run: .venv/bin/ruff format backend alembic bench tests scripts examples" >&2; status=1; }
.venv/bin/mypy || status=1
mkdir -p build
.venv/bin/lint-imports --no-cache >build/lint-imports.log 2>&1 || { cat build/lint-imports.log; status=1; }
.venv/bin/python scripts/import_cycles.py || status=1
exit "$status"

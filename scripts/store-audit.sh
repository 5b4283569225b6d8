#!/usr/bin/env bash
# Check that every store function (a function of ilcrc.service.* whose first parameter is `session`: the queries of
# repository.py and of the studies' stores) runs on PostgreSQL at least once in what scripts/test.sh runs there: its
# PostgreSQL pass (`-m "store and not sqlite_file"`, the live services on PostgreSQL) and the in-process store tests,
# which run on both databases in the main pass. Prints the functions that never ran on PostgreSQL; exit 1 if any.
# A measuring tool (tests/support/store_audit/), about as long as the PostgreSQL pass and those tests.
set -uo pipefail
cd "$(dirname "$0")/.."
log=$(mktemp)
trap 'rm -f "$log"' EXIT
audit=(env STORE_AUDIT_LOG="$log" PYTHONPATH="$PWD/tests/support/store_audit:$PWD")
"${audit[@]}" ILCRC_TEST_DATABASE=postgresql .venv/bin/python -m pytest -n auto --dist loadfile -q -p no:cacheprovider \
  tests/service -m "store and not sqlite_file" || echo "(the PostgreSQL pass failed: the list below may be short)"
"${audit[@]}" .venv/bin/python -m pytest -n auto --dist loadfile -q -p no:cacheprovider tests/service \
  -m "store and sqlite_file" -k postgresql || echo "(the in-process tests failed: the list below may be short)"
.venv/bin/python -c "import sys; from tests.support.store_audit.sitecustomize import report; sys.exit(report(sys.argv[1]) > 0)" \
  "$log"

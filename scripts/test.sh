#!/usr/bin/env bash
# Install what the tests need (.venv; Debian's chromium for the browser tests, postgresql for the store's
# tests on PostgreSQL and gcc for the C export's), run the lint and type gate, then the whole test suite.
set -uo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh || exit 1
missing=()
[ -x /usr/bin/chromium ] || missing+=(chromium)
compgen -G "/usr/lib/postgresql/*/bin/postgres" >/dev/null || missing+=(postgresql)
command -v gcc >/dev/null || missing+=(gcc)
if [ "${#missing[@]}" -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null \
    || { echo "could not install Debian's ${missing[*]} (needed by the browser, PostgreSQL and C export tests)" >&2; exit 1; }
fi
bash scripts/lint.sh || { echo "the lint and type gate failed (scripts/lint.sh)" >&2; exit 1; }
# On every CPU (pytest-xdist); --dist loadfile keeps a module's tests, and the service they share, on one worker.
.venv/bin/python -m pytest -n auto --dist loadfile "$@"
rc=$?
if [ "$rc" -eq 5 ]; then
  echo "pytest collected no tests: the suite is missing or every test was deselected" >&2
  exit 1
fi
[ "$rc" -eq 0 ] || exit "$rc"
if [ "$#" -eq 0 ]; then
  # The service's tests once more with every live service on PostgreSQL (tests/service/conftest.py).
  echo "== the service tests on PostgreSQL"
  ILCRC_TEST_DATABASE=postgresql .venv/bin/python -m pytest -n auto --dist loadfile tests/service -m "not sqlite_file" -q \
    -p no:cacheprovider
  rc=$?
  [ "$rc" -eq 5 ] && { echo "the PostgreSQL pass collected no tests" >&2; exit 1; }
fi
exit "$rc"

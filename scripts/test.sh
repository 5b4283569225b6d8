#!/usr/bin/env bash
# Install what the tests need (.venv; Debian's chromium for the browser tests, postgresql for the store's tests
# on PostgreSQL, nginx for the reverse-proxy test, nodejs for the dashboard's JavaScript unit tests, gcc for the
# C export's), then run them:
#
#   bash scripts/test.sh           the full suite, what CI runs: the lint and type gate, the main pass (every test;
#                                  the live services on SQLite files), the tests that touch the store again with
#                                  every live service on PostgreSQL (marker `store`), and `node --test tests/js/`
#   bash scripts/test.sh --quick   for iteration: every test that needs no browser (marker `browser`) and starts
#                                  no long-lived process of its own (marker `slow`: restarts, outages, clusters,
#                                  rigs, CLIs in subprocesses), and `node --test tests/js/`; no lint, no PostgreSQL
#                                  pass (under 3 minutes calm)
#   bash scripts/test.sh ARGS...   the main pass with these pytest arguments (a path, -k, -m) and nothing else
#
# The last line gives the wall time of each pass.
set -uo pipefail
cd "$(dirname "$0")/.."
# A Python told not to write bytecode (PYTHONDONTWRITEBYTECODE, as in many images) would compile the project's
# modules again in each of the suite's Python processes (every service, its forkserver, every CLI it runs) and
# rewrite every test module again in each pytest worker: about 1 CPU-s a service start and 6 s a worker.
# The caches go to __pycache__ beside the sources, which git ignores.
unset PYTHONDONTWRITEBYTECODE
quick=0
if [ "${1:-}" = "--quick" ]; then
  quick=1
  shift
fi
passes=()
started=$SECONDS
timed() { # timed NAME COMMAND...: run COMMAND and note its wall time under NAME
  local name=$1 t0=$SECONDS rc
  shift
  "$@"
  rc=$?
  passes+=("$name $((SECONDS - t0)) s")
  return "$rc"
}
report() {
  local IFS=","
  echo "== wall time: ${passes[*]}; in all $((SECONDS - started)) s"
}
trap report EXIT

install() {
  bash scripts/bootstrap.sh || return 1
  local missing=()
  [ -x /usr/bin/chromium ] || missing+=(chromium)
  compgen -G "/usr/lib/postgresql/*/bin/postgres" >/dev/null || missing+=(postgresql)
  command -v nginx >/dev/null || [ -x /usr/sbin/nginx ] || missing+=(nginx)
  command -v node >/dev/null || missing+=(nodejs)
  command -v gcc >/dev/null || missing+=(gcc)
  if [ "${#missing[@]}" -gt 0 ]; then
    local SUDO=""
    [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null \
      || { echo "could not install Debian's ${missing[*]} (needed by the browser, PostgreSQL, proxy, JavaScript and C export tests)" >&2; return 1; }
  fi
}

pytest_pass() { # pytest_pass WHAT ARGS...: pytest on every CPU; exit status 5 (nothing collected) is a failure
  local what=$1 rc
  shift
  # pytest-xdist: --dist loadfile keeps a module's tests, and the module fixtures they share, on one worker
  .venv/bin/python -m pytest -n auto --dist loadfile "$@"
  rc=$?
  if [ "$rc" -eq 5 ]; then
    echo "$what collected no tests: the suite is missing or every test was deselected" >&2
    return 1
  fi
  return "$rc"
}

js_pass() { # node --test tests/js/: the dashboard's pure functions
  if ! command -v node >/dev/null; then
    echo "node is missing: the JavaScript unit tests (tests/js/) need Debian's nodejs" >&2
    return 1
  fi
  if [ -z "$(find tests/js -name '*.test.*js' 2>/dev/null | head -1)" ]; then
    echo "== no JavaScript unit tests in tests/js/ (*.test.mjs): nothing for node --test"
    return 0
  fi
  local out rc
  out=$(mktemp)
  node --test --test-reporter=spec tests/js/ 2>&1 | tee "$out"
  rc=${PIPESTATUS[0]}
  if [ "$rc" -eq 0 ] && grep -qE "(^|[^a-z])tests 0$" "$out"; then
    echo "node --test found no tests in the files of tests/js/" >&2
    rc=1
  fi
  rm -f "$out"
  return "$rc"
}

timed install install || exit 1
if [ "$quick" -eq 1 ]; then
  timed "main pass (no browser, not slow)" pytest_pass "the quick pass" -m "not browser and not slow" "$@" || exit $?
  echo "== the dashboard's JavaScript unit tests (node --test)"
  timed "node --test" js_pass || exit $?
  exit 0
fi
timed lint bash scripts/lint.sh || { echo "the lint and type gate failed (scripts/lint.sh)" >&2; exit 1; }
timed "main pass" pytest_pass "pytest" "$@" || exit $?
[ "$#" -eq 0 ] || exit 0
# The store's tests once more with every live service on PostgreSQL (tests/service/conftest.py); the in-process
# store tests (marked sqlite_file) already ran on both databases in the main pass.
echo "== the store's tests on PostgreSQL"
ILCRC_TEST_DATABASE=postgresql timed "PostgreSQL pass" pytest_pass "the PostgreSQL pass" tests/service \
  -m "store and not sqlite_file" -q -p no:cacheprovider || exit $?
echo "== the dashboard's JavaScript unit tests (node --test)"
timed "node --test" js_pass

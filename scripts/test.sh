#!/usr/bin/env bash
# Install what the tests need (.venv, Debian's chromium for the browser tests) and run the whole suite.
set -uo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh || exit 1
if [ ! -x /usr/bin/chromium ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium >/dev/null \
    || { echo "could not install Debian's chromium (needed by the browser tests)" >&2; exit 1; }
fi
.venv/bin/python -m pytest "$@"
rc=$?
if [ "$rc" -eq 5 ]; then
  echo "pytest collected no tests: the suite is missing or every test was deselected" >&2
  exit 1
fi
exit "$rc"

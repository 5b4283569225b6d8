#!/usr/bin/env bash
# Run a command with CPU-bound processes beside it, to find the tests that pass only on a calm machine (a test
# that waits on the clock instead of on its event fails here first):
#   bash scripts/with-cpu-hog.sh bash scripts/test.sh       # HOGS=2 busy loops, stopped when the command ends
set -uo pipefail
hogs=()
stop() { [ "${#hogs[@]}" -eq 0 ] || kill "${hogs[@]}" 2>/dev/null; }
trap stop EXIT
for _ in $(seq "${HOGS:-2}"); do
  python3 -c "while True: pass" &
  hogs+=($!)
done
echo "== ${#hogs[@]} CPU hogs (pids ${hogs[*]}) beside: $*" >&2
"$@"

#!/usr/bin/env bash
# Issue 29's way on loopback, end to end: a service, a design run (the three-axis gantry, ILC with two models,
# friction + saturation, 50 trials), its controller exported as C and compiled, `ilcrc rig simulate` (the engine's
# plant and rig effects) against `ilcrc rig bridge --compiled` in lockstep, and the measured run compared with the
# simulated run of the same spec, trial by trial. Prints each step and the largest relative difference.
#   bash scripts/rig-loopback.sh [TRIALS]     (needs .venv: scripts/bootstrap.sh; and gcc)
set -euo pipefail
cd "$(dirname "$0")/.."
TRIALS=${1:-50}
PY=.venv/bin/python
WORK=$(mktemp -d)
trap 'kill "${SERVE:-}" "${BRIDGE:-}" 2>/dev/null || true; rm -rf "$WORK"' EXIT
PORT=$($PY -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
URL=http://127.0.0.1:$PORT
cat > "$WORK/spec.json" <<JSON
{"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": $TRIALS,
 "rig": {"friction": {}, "saturation": {"limit": 4.6}}, "disturbance": {"amplitude": 3.0, "harmonic": 5}}
JSON
$PY -m ilcrc.cli serve --db "$WORK/ilcrc.db" --port "$PORT" --viewer-port 0 --workers 1 > "$WORK/serve.log" 2>&1 &
SERVE=$!
until curl -sf "$URL/api/health" > /dev/null; do sleep 0.5; done
echo "service on $URL; uptime: $(uptime)"
RUN=$($PY -c 'import json, sys, httpx
r = httpx.post(sys.argv[1] + "/api/runs", json={"spec": json.load(open(sys.argv[2]))}, timeout=60).json()
print(r["id"])' "$URL" "$WORK/spec.json")
until [ "$(curl -s "$URL/api/runs/$RUN" | $PY -c 'import json, sys; print(json.load(sys.stdin)["status"])')" = done ]; do
  sleep 0.5
done
echo "design run $RUN simulated by the service ($TRIALS trials)"
$PY -m ilcrc.cli export --run "$RUN" --url "$URL" --format c --out "$WORK/c"
gcc -std=c99 -O2 -Wall -Wextra -Werror -shared -fPIC "$WORK/c/ilcrc_controller.c" -o "$WORK/c/libilcrc.so"
echo "compiled $WORK/c/libilcrc.so (gcc -std=c99 -O2 -Wall -Wextra -Werror)"
$PY -m ilcrc.cli rig bridge --run "$RUN" --listen 127.0.0.1:0 --url "$URL" --compiled "$WORK/c/libilcrc.so" \
  > "$WORK/bridge.log" 2>&1 &
BRIDGE=$!
until grep -q "listening on" "$WORK/bridge.log"; do sleep 0.2; done
BPORT=$(sed -n 's/.*listening on 127.0.0.1:\([0-9]*\).*/\1/p' "$WORK/bridge.log")
time $PY -m ilcrc.cli rig simulate --spec "$WORK/spec.json" --connect "127.0.0.1:$BPORT"
wait "$BRIDGE"
cat "$WORK/bridge.log"
MEASURED=$(sed -n 's/^measured run \([0-9]*\) opened.*/\1/p' "$WORK/bridge.log")
$PY - "$URL" "$RUN" "$MEASURED" "$TRIALS" <<'PYTHON'
import sys

import httpx
import numpy as np

url, simulated, measured, trials = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
run = httpx.get(f"{url}/api/runs/{measured}").json()
print(f"measured run {measured}: {run['status']}, kind {run['kind']}, design run {run['design_run_id']}, "
      f"{run['progress']['trial']} trials; ended: {run['measurement']['ended']}")
signals = {}
for rid in (simulated, measured):
    signals[rid] = [httpx.get(f"{url}/api/runs/{rid}/trials/{k}").json()["axes"] for k in range(1, trials + 1)]
worst = 0.0
for axis in signals[simulated][0]:
    for name in ("y", "u", "e"):
        a, b = (np.array([t[axis][name] for t in signals[rid]]) for rid in (simulated, measured))
        worst = max(worst, float(np.max(np.abs(b - a)) / np.max(np.abs(a))))
mse = [httpx.get(f"{url}/api/runs/{rid}/metrics").json()["mse"] for rid in (simulated, measured)]
print(f"largest difference of y, u, e over {trials} trials and the axes, relative to the signal: {worst:.3g}")
print(f"MSE trial 1 / {trials}: simulated {mse[0][0]:.4e} / {mse[0][-1]:.4e}, measured {mse[1][0]:.4e} / {mse[1][-1]:.4e}")
sys.exit(0 if worst <= 1e-9 else 1)
PYTHON

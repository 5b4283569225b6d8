#!/usr/bin/env bash
# Install what the service needs into .venv (the runtime lock only, not the test tools) and start it on
# localhost: API + dashboard, and the 3D view. Arguments go to `ilcrc serve` (`--port 8001`, `--workers 2`).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh runtime
exec .venv/bin/ilcrc serve "$@"

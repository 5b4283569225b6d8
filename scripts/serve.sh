#!/usr/bin/env bash
# Install what the service needs (.venv) and start it on localhost: API + dashboard, and the 3D view.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh
exec .venv/bin/ilcrc serve "$@"

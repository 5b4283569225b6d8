#!/usr/bin/env bash
# Build the lab image and run docker/compose.yml as a lab would, with podman: wait for health, complete a run
# through the API, load the dashboard and the 3D view, restart the stack and find the run again, then remove
# the containers, volumes and network. Slow (minutes): not part of scripts/test.sh.
#
#   bash scripts/container-test.sh
#
# Options (environment), for machines whose container setup needs them:
#   ILCRC_CONTAINER_RUNTIME=runc   OCI runtime for podman (crun fails with "cgroups in hybrid mode not
#                                  supported" on some hosts; Debian's runc works there)
#   ILCRC_CONTAINER_ULIMITS=1024   run containers with nofile and nproc lowered to this (podman's default
#                                  raises them, which fails with "setrlimit ...: Operation not permitted"
#                                  inside a restricted host)
#   ILCRC_PIP_CA=FILE              CA bundle for pip inside the build, where a proxy intercepts TLS
#   ILCRC_BASE=IMAGE               base image (default: localhost/ilcrc-base:bookworm, built from Debian's
#                                  packages by scripts/base-image.sh if missing; needs no registry)
#   ILCRC_CTEST_PORT=18000         host ports of the API and the 3D view (loopback only), chosen apart from
#   ILCRC_CTEST_VIEWER_PORT=18080  a service already running on 8000/8080
#   ILCRC_CTEST_POSTGRES=1         run with the postgres profile as well
#   ILCRC_CTEST_KEEP_IMAGES=0      remove the images built here at the end (default: keep them as a cache)
# The first two are written to a temporary containers.conf (CONTAINERS_CONF) for this script only.
set -euo pipefail
cd "$(dirname "$0")/.."

PODMAN_COMPOSE_VERSION=1.6.0
PROJECT=ilcrc-ctest
PORT=${ILCRC_CTEST_PORT:-18000}
VIEWER_PORT=${ILCRC_CTEST_VIEWER_PORT:-18080}
export ILCRC_BASE=${ILCRC_BASE:-localhost/ilcrc-base:bookworm}
IMAGE=localhost/ilcrc:ctest
PG_IMAGE=localhost/ilcrc-postgres:ctest
work=$(mktemp -d)
# the README's SQLite backup: a consistent copy while the service runs (sqlite3's backup API), to stdout
SQLITE_BACKUP='import sqlite3, sys, tempfile
with tempfile.NamedTemporaryFile() as f:
    sqlite3.connect("/data/ilcrc.db").backup(sqlite3.connect(f.name))
    sys.stdout.buffer.write(open(f.name, "rb").read())'
step() { printf '\n== %s (%ds)\n' "$*" "$SECONDS"; }
fail() { echo "FAIL: $*" >&2; exit 1; }

# --- tools: podman from Debian, podman-compose pinned from PyPI (Debian's 1.0.3 ignores profiles)
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
if ! command -v podman >/dev/null; then
  $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq podman >/dev/null
fi
if [ "${ILCRC_CONTAINER_RUNTIME:-}" = runc ] && ! command -v runc >/dev/null; then
  $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq runc >/dev/null
fi
tools=build/deploy-tools
if [ ! -x "$tools/bin/podman-compose" ] || ! "$tools/bin/podman-compose" --version 2>/dev/null | grep -q "$PODMAN_COMPOSE_VERSION"; then
  python3 -m venv "$tools"
  "$tools/bin/python" -m pip install --quiet "podman-compose==$PODMAN_COMPOSE_VERSION"
fi
compose=("$tools/bin/podman-compose" -p "$PROJECT" --env-file "$work/env" -f docker/compose.yml)
if [ "${ILCRC_CTEST_POSTGRES:-0}" = 1 ]; then compose+=(--profile postgres); fi

# --- machine-specific options, as a containers.conf of this run only
{
  echo "[containers]"
  if [ -n "${ILCRC_CONTAINER_ULIMITS:-}" ]; then
    n=$ILCRC_CONTAINER_ULIMITS
    echo "default_ulimits = [\"nofile=$n:$n\", \"nproc=$n:$n\"]"
  fi
  echo "[engine]"
  if [ -n "${ILCRC_CONTAINER_RUNTIME:-}" ]; then echo "runtime = \"$ILCRC_CONTAINER_RUNTIME\""; fi
} >"$work/containers.conf"
export CONTAINERS_CONF=$work/containers.conf

cleanup() {
  local rc=$?
  step "tear down"
  "${compose[@]}" down -v >/dev/null 2>&1 || true
  for v in $(podman volume ls -q --filter "label=com.docker.compose.project=$PROJECT"); do podman volume rm -f "$v" >/dev/null; done
  for n in $(podman network ls -q --filter "label=com.docker.compose.project=$PROJECT"); do podman network rm -f "$n" >/dev/null; done
  if [ "${ILCRC_CTEST_KEEP_IMAGES:-1}" = 0 ]; then podman rmi -f "$IMAGE" "$PG_IMAGE" >/dev/null 2>&1 || true; fi
  left=$(podman ps -a -q --filter "label=com.docker.compose.project=$PROJECT")
  [ -z "$left" ] || echo "containers left: $left" >&2
  rm -rf "$work"
  [ "$rc" -eq 0 ] && echo "container test passed in ${SECONDS}s" || echo "container test FAILED" >&2
  exit "$rc"
}
trap cleanup EXIT

step "can podman run a container here?"
case "$ILCRC_BASE" in
  localhost/ilcrc-base:*) ILCRC_BASE_IMAGE=$ILCRC_BASE bash scripts/base-image.sh ;;
esac
if ! out=$(podman run --rm "$ILCRC_BASE" true 2>&1); then
  echo "$out" >&2
  case "$out" in
    *setrlimit*) fail "podman cannot raise the containers' limits here: set ILCRC_CONTAINER_ULIMITS=1024" ;;
    *"hybrid mode"*|*cgroup*) fail "crun cannot use this host's cgroups: set ILCRC_CONTAINER_RUNTIME=runc" ;;
    *) fail "podman cannot run $ILCRC_BASE (output above)" ;;
  esac
fi
echo "yes (base $ILCRC_BASE)"

step "build $IMAGE"
build=(podman build --format docker --build-arg "BASE=$ILCRC_BASE")  # docker format keeps HEALTHCHECK
if [ -n "${ILCRC_PIP_CA:-}" ]; then build+=(--secret "id=pip-ca,src=$ILCRC_PIP_CA"); fi
start=$SECONDS
"${build[@]}" -f docker/Dockerfile -t "$IMAGE" . >"$work/build.log" 2>&1 || { tail -30 "$work/build.log"; fail "image build"; }
echo "built in $((SECONDS - start))s: $(podman image inspect --format '{{.Size}}' "$IMAGE" | awk '{printf "%d MB", $1/1e6}')"
if [ "${ILCRC_CTEST_POSTGRES:-0}" = 1 ]; then
  "${build[@]}" -t "$PG_IMAGE" docker/postgres >"$work/build-pg.log" 2>&1 || { tail -30 "$work/build-pg.log"; fail "postgres image build"; }
  echo "built $PG_IMAGE"
fi

token=$(python3 -c 'import secrets; print(secrets.token_urlsafe(32))')
pg_password=$(python3 -c 'import secrets; print(secrets.token_hex(16))')
{
  echo "ILCRC_API_TOKEN=$token"
  echo "ILCRC_PUBLISH=127.0.0.1"
  echo "ILCRC_PORT=$PORT"
  echo "ILCRC_VIEWER_PORT=$VIEWER_PORT"
  echo "ILCRC_IMAGE=$IMAGE"
  echo "ILCRC_POSTGRES_IMAGE=$PG_IMAGE"
  if [ "${ILCRC_CTEST_POSTGRES:-0}" = 1 ]; then
    echo "ILCRC_POSTGRES_PASSWORD=$pg_password"
    echo "ILCRC_DATABASE_URL=postgresql+psycopg://ilcrc:$pg_password@postgres:5432/ilcrc"
  fi
} >"$work/env"

service_container() { podman ps -q --filter "label=com.docker.compose.project=$PROJECT" --filter "label=com.docker.compose.service=ilcrc"; }

wait_healthy() {  # the image's own HEALTHCHECK (podman runs it on demand: no systemd timers needed)
  local deadline=$((SECONDS + ${1:-120})) id
  until id=$(service_container) && [ -n "$id" ] && podman healthcheck run "$id" >/dev/null 2>&1; do
    if [ "$SECONDS" -ge "$deadline" ]; then
      if [ -n "${id:-}" ]; then podman logs --tail 30 "$id" >&2; fi
      fail "the service is not healthy after ${1:-120}s"
    fi
    sleep 1
  done
  echo "healthy after $((SECONDS - started))s"
}

step "compose up"
started=$SECONDS
"${compose[@]}" up -d >"$work/up.log" 2>&1 || { cat "$work/up.log"; fail "compose up"; }
podman ps --filter "label=com.docker.compose.project=$PROJECT" --format '{{.Names}}  {{.Ports}}'
wait_healthy 180
podman logs "$(service_container)" 2>&1 | grep -m1 "database" || true  # which store it opened
if [ "${ILCRC_CTEST_POSTGRES:-0}" = 1 ]; then
  podman logs "$(service_container)" 2>&1 | grep -q "database postgresql" || fail "the service is not on PostgreSQL"
fi

# The API from the host, as a lab client would: loopback port, bearer token, the client header.
api() { python3 - "$@" <<'PY'
import json, sys, time, urllib.error, urllib.request
base, token, action = sys.argv[1], sys.argv[2], sys.argv[3]
def get(path, timeout=10):
    with urllib.request.urlopen(base + path, timeout=timeout) as r:
        return r.status, r.read()
if action == "submit":
    spec = {"scheme": {"mode": "ilc", "models": 1, "error_path": "current"}, "trials": 3, "axes": {"z": {}}}
    body = json.dumps({"spec": spec, "name": "container test"}).encode()
    unauth = urllib.request.Request(base + "/api/runs", data=body, method="POST",
                                    headers={"Content-Type": "application/json", "X-Requested-With": "ilcrc"})
    try:
        urllib.request.urlopen(unauth, timeout=10)
        sys.exit("a POST without the token was accepted")
    except urllib.error.HTTPError as e:
        assert e.code == 401, e.code
    req = urllib.request.Request(base + "/api/runs", data=body, method="POST", headers={
        "Content-Type": "application/json", "X-Requested-With": "ilcrc", "Authorization": f"Bearer {token}"})
    with urllib.request.urlopen(req, timeout=30) as r:
        run = json.load(r)
    deadline = time.monotonic() + 300
    while run["status"] not in ("done", "failed", "cancelled"):
        if time.monotonic() > deadline:
            sys.exit(f"run {run['id']} still {run['status']} after 300 s")
        time.sleep(0.5)
        run = json.loads(get(f"/api/runs/{run['id']}")[1])
    if run["status"] != "done":
        sys.exit(f"run {run['id']} ended {run['status']}: {run}")
    print(run["id"])
elif action == "find":
    run = json.loads(get(f"/api/runs/{sys.argv[4]}")[1])
    assert run["status"] == "done", run
    print(f"run {run['id']} ({run['name']}) is {run['status']}, final MSE {run['summary']['final_mse']:.3g}")
elif action == "delete":
    req = urllib.request.Request(f"{base}/api/runs/{sys.argv[4]}", method="DELETE",
                                 headers={"X-Requested-With": "ilcrc", "Authorization": f"Bearer {token}"})
    with urllib.request.urlopen(req, timeout=10) as r:
        assert r.status == 204, r.status
    try:
        get(f"/api/runs/{sys.argv[4]}")
        sys.exit("the deleted run is still there")
    except urllib.error.HTTPError as e:
        assert e.code == 404, e.code
    print(f"run {sys.argv[4]} deleted")
elif action == "pages":
    viewer_base = sys.argv[4]
    status, page = get("/")
    assert status == 200 and b"<html" in page.lower(), (status, page[:200])
    health = json.loads(get("/api/health")[1])
    assert health["auth"]["token_required"] is True, health
    print(f"dashboard: {status}, {len(page)} bytes; health: {health}")
    with urllib.request.urlopen(viewer_base + "/", timeout=20) as r:
        page = r.read()
        assert r.status == 200 and b"<html" in page.lower(), (r.status, page[:200])
        print(f"3D view: {r.status}, {len(page)} bytes")
PY
}
base=http://127.0.0.1:$PORT

step "a run through the API"
run_id=$(api "$base" "$token" submit) || fail "the run"
echo "run $run_id done"
api "$base" "$token" find "$run_id"

step "the dashboard and the 3D view"
api "$base" "$token" pages "http://127.0.0.1:$VIEWER_PORT" || fail "the pages"

step "restart the stack (down, up): the run is kept in the volume"
"${compose[@]}" down >"$work/down.log" 2>&1 || { cat "$work/down.log"; fail "compose down"; }
[ -z "$(podman ps -a -q --filter "label=com.docker.compose.project=$PROJECT")" ] || fail "containers left after down"
started=$SECONDS
"${compose[@]}" up -d >"$work/up.log" 2>&1 || { cat "$work/up.log"; fail "compose up again"; }
wait_healthy 180
api "$base" "$token" find "$run_id" || fail "the run after the restart"

# The README's backup and restore commands: back up, delete the run, restore, find the run again.
step "backup, delete the run, restore"
if [ "${ILCRC_CTEST_POSTGRES:-0}" = 1 ]; then
  "${compose[@]}" exec -T postgres pg_dump -U ilcrc -Fc ilcrc >"$work/ilcrc.dump" 2>"$work/backup.log" \
    || { cat "$work/backup.log"; fail "pg_dump"; }
  echo "pg_dump: $(stat -c %s "$work/ilcrc.dump") bytes"
  api "$base" "$token" delete "$run_id"
  "${compose[@]}" stop ilcrc >/dev/null 2>&1
  "${compose[@]}" exec -T postgres pg_restore -U ilcrc -d ilcrc --clean --if-exists <"$work/ilcrc.dump" \
    >"$work/restore.log" 2>&1 || { cat "$work/restore.log"; fail "pg_restore"; }
else
  "${compose[@]}" exec -T ilcrc python3 -c "$SQLITE_BACKUP" >"$work/ilcrc-backup.db" 2>"$work/backup.log" \
    || { cat "$work/backup.log"; fail "the SQLite backup"; }
  echo "SQLite backup: $(stat -c %s "$work/ilcrc-backup.db") bytes"
  api "$base" "$token" delete "$run_id"
  "${compose[@]}" stop ilcrc >/dev/null 2>&1
  # a folder the container's user (uid 1000) may read; $work itself is private
  mkdir -m 755 "$work/backup" && install -m 644 "$work/ilcrc-backup.db" "$work/backup/"
  podman run --rm -v "${PROJECT}_ilcrc-data:/data" -v "$work/backup:/backup:ro" "$IMAGE" \
    sh -c 'cp /backup/ilcrc-backup.db /data/ilcrc.db && rm -f /data/ilcrc.db-wal /data/ilcrc.db-shm' \
    2> >(grep -v systemd >&2) || fail "the SQLite restore"
fi
started=$SECONDS
"${compose[@]}" start ilcrc >/dev/null 2>&1
wait_healthy 180
api "$base" "$token" find "$run_id" || fail "the run after the restore"

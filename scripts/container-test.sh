#!/usr/bin/env bash
# The lab deployment as README.md's "Lab deployment" writes it, with podman: the README's own commands (read
# from the README, the blocks marked <!-- ctest: NAME -->, so that they cannot drift), run in a copy of this
# checkout: configure, build, up; then a run through the API, the dashboard and the 3D view, the settings the
# container sees (ILCRC_WORKERS=1 from docker/.env), a restart of the stack, backup, delete the run, restore,
# find the run again; and a rebuild after a source edit, timed. Then it removes its containers, volumes and
# network. Slow (minutes): not part of scripts/test.sh.
#
#   bash scripts/container-test.sh
#
# Options (environment), for machines whose container setup needs them (README "When a container cannot start"):
#   ILCRC_CONTAINER_ULIMITS=1024   containers' nofile and nproc limits ("setrlimit ...: Operation not permitted"
#                                  from crun, "error setting rlimits ... operation not permitted" from runc)
#   ILCRC_CONTAINER_RUNTIME=runc   podman's OCI runtime (crun: "cgroups in hybrid mode not supported")
#   ILCRC_PIP_CA=FILE              a CA bundle for pip inside the build, where a proxy intercepts TLS
#   ILCRC_CTEST_PORT=18000         host ports of the API and the 3D view (loopback only), chosen apart from
#   ILCRC_CTEST_VIEWER_PORT=18080  a service already running on 8000/8080
#   ILCRC_CTEST_POSTGRES=1         on PostgreSQL (the README's postgres blocks) instead of SQLite
#   ILCRC_CTEST_KEEP_IMAGES=0      remove the images built here at the end (default: keep them as a cache)
# The first two go to a containers.conf of this run only (CONTAINERS_CONF), as the README advises.
set -euo pipefail
cd "$(dirname "$0")/.."
checkout=$PWD

PROJECT=ilcrc-ctest
PORT=${ILCRC_CTEST_PORT:-18000}
VIEWER_PORT=${ILCRC_CTEST_VIEWER_PORT:-18080}
IMAGE=localhost/ilcrc:ctest
PG_IMAGE=localhost/ilcrc-postgres:ctest
POSTGRES=${ILCRC_CTEST_POSTGRES:-0}
work=$(mktemp -d)
step() { printf '\n== %s (%ds)\n' "$*" "$SECONDS"; }
fail() { echo "FAIL: $*" >&2; exit 1; }

readme_block() {  # the shell block that follows `<!-- ctest: NAME -->` in the README
  local block
  block=$(awk -v marker="<!-- ctest: $1 -->" '
    $0 == marker { found = 1; next }
    found && /^```sh$/ { inside = 1; next }
    inside && /^```$/ { exit }
    inside { print }' "$checkout/README.md")
  [ -n "$block" ] || fail "README.md has no block <!-- ctest: $1 -->"
  printf '%s\n' "$block"
}
readme() {  # run the README's block NAME in this shell (its variables, like COMPOSE, stay set)
  echo "\$ $(readme_block "$1" | sed '2,$s/^/  /')"
  eval "$(readme_block "$1")"
}

# --- tools: podman from Debian, podman-compose at the version the README installs (in a folder of its own)
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
need=()
command -v podman >/dev/null || need+=(podman)
if [ "${ILCRC_CONTAINER_RUNTIME:-}" = runc ] && ! command -v runc >/dev/null; then need+=(runc); fi
if [ "${#need[@]}" -gt 0 ]; then
  $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
fi
compose_version=$(grep -o 'podman-compose==[0-9.]*' README.md | head -1 | cut -d= -f3)
[ -n "$compose_version" ] || fail "README.md names no podman-compose==VERSION"
tools=build/deploy-tools
if ! "$tools/bin/podman-compose" --version 2>/dev/null | grep -q "$compose_version"; then
  python3 -m venv "$tools"
  "$tools/bin/python" -m pip install --quiet "podman-compose==$compose_version"
fi
export PATH=$checkout/$tools/bin:$PATH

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
export COMPOSE_PROJECT_NAME=$PROJECT  # apart from a real deployment's `ilcrc` project

# --- a copy of the checkout (tracked and new files as they are now), where the README's commands run
mkdir "$work/repo"
git ls-files -z --cached --others --exclude-standard | xargs -0 cp --parents -t "$work/repo" 2>/dev/null || true
cd "$work/repo"

cleanup() {
  local rc=$?
  step "tear down"
  cd "$work/repo"
  podman-compose -f docker/compose.yml --profile postgres down -v >/dev/null 2>&1 || true
  for v in $(podman volume ls -q --filter "label=com.docker.compose.project=$PROJECT"); do podman volume rm -f "$v" >/dev/null; done
  for n in $(podman network ls -q --filter "label=com.docker.compose.project=$PROJECT"); do podman network rm -f "$n" >/dev/null; done
  if [ "${ILCRC_CTEST_KEEP_IMAGES:-1}" = 0 ]; then podman rmi -f "$IMAGE" "$PG_IMAGE" >/dev/null 2>&1 || true; fi
  left=$(podman ps -a -q --filter "label=com.docker.compose.project=$PROJECT")
  [ -z "$left" ] || echo "containers left: $left" >&2
  cd / && rm -rf "$work"
  [ "$rc" -eq 0 ] && echo "container test passed in ${SECONDS}s" || echo "container test FAILED after ${SECONDS}s" >&2
  exit "$rc"
}
trap cleanup EXIT

step "configure (README: configure)"
readme configure
{  # this test's own settings, after the README's (the later line wins)
  echo "ILCRC_PORT=$PORT"
  echo "ILCRC_VIEWER_PORT=$VIEWER_PORT"
  echo "ILCRC_IMAGE=$IMAGE"
  echo "ILCRC_POSTGRES_IMAGE=$PG_IMAGE"
  echo "ILCRC_WORKERS=1"  # a setting compose does not name: it must reach the container through env_file
  if [ -n "${ILCRC_PIP_CA:-}" ]; then echo "ILCRC_PIP_CA=$ILCRC_PIP_CA"; fi
  if [ "$POSTGRES" = 1 ]; then
    pg_password=$(python3 -c 'import secrets; print(secrets.token_hex(16))')
    echo "ILCRC_POSTGRES_PASSWORD=$pg_password"
    echo "ILCRC_DATABASE_URL=postgresql+psycopg://ilcrc:$pg_password@postgres:5432/ilcrc"
  fi
} >>docker/.env
token=$(sed -n 's/^ILCRC_API_TOKEN=//p' docker/.env | tail -1)
[ -n "$token" ] || fail "the README's configure block set no ILCRC_API_TOKEN"
base=$(sed -n 's/^ILCRC_BASE=//p' docker/.env | tail -1)

step "can podman run a container here?"
case "$base" in localhost/ilcrc-base:*) ILCRC_BASE_IMAGE=$base bash scripts/base-image.sh ;; esac
if ! out=$(podman run --rm "${base:?the README sets ILCRC_BASE}" true 2>&1); then
  echo "$out" >&2
  case "$out" in
    *rlimit*) fail "podman cannot set the containers' limits here: set ILCRC_CONTAINER_ULIMITS=1024" ;;
    *"hybrid mode"*|*cgroup*) fail "crun cannot use this host's cgroups: set ILCRC_CONTAINER_RUNTIME=runc" ;;
    *) fail "podman cannot run $base (output above)" ;;
  esac
fi
echo "yes (base $base)"

step "build (README: build)"
started=$SECONDS
readme build >"$work/build.log" 2>&1 || { tail -30 "$work/build.log"; fail "the image build"; }
echo "built in $((SECONDS - started))s: $(podman image inspect --format '{{.Size}}' "$IMAGE" | awk '{printf "%d MB", $1/1e6}')"
if [ "$POSTGRES" = 1 ]; then
  bash scripts/image.sh postgres >"$work/build-pg.log" 2>&1 || { tail -30 "$work/build-pg.log"; fail "postgres image"; }
  echo "built $PG_IMAGE"
fi

service_container() { podman ps -q --filter "label=com.docker.compose.project=$PROJECT" --filter "label=com.docker.compose.service=ilcrc"; }
wait_healthy() {  # the image's own HEALTHCHECK, /api/ready (podman runs it on demand: no systemd timers needed)
  local deadline=$((SECONDS + ${1:-180})) id
  until id=$(service_container) && [ -n "$id" ] && podman healthcheck run "$id" >/dev/null 2>&1; do
    if [ "$SECONDS" -ge "$deadline" ]; then
      if [ -n "${id:-}" ]; then podman logs --tail 30 "$id" >&2; fi
      fail "the service is not healthy after ${1:-180}s"
    fi
    sleep 1
  done
  echo "healthy (ready) after $((SECONDS - up_at))s"
}
up() {  # the README's up block (it sets COMPOSE), then the wait for readiness
  up_at=$SECONDS
  if [ "$POSTGRES" = 1 ]; then readme postgres-up; else readme up; fi >"$work/up.log" 2>&1 || { cat "$work/up.log"; fail "compose up"; }
  wait_healthy 180
}

step "up (README: up)"
up
podman ps --filter "label=com.docker.compose.project=$PROJECT" --format '{{.Names}}  {{.Ports}}'
logs=$(podman logs "$(service_container)" 2>&1)
grep -m1 "upgraded from\|at revision" <<<"$logs" || fail "the service logged no migration step"
if [ "$POSTGRES" = 1 ]; then grep -q "database postgresql" <<<"$logs" || fail "the service is not on PostgreSQL"; fi

step "the settings in docker/.env reach the container"
config=$($COMPOSE exec -T ilcrc ilcrc serve --print-config)
python3 -c 'import json, sys; c = json.load(sys.stdin); assert c["workers"] == 1, c; print("workers:", c["workers"])' <<<"$config" \
  || fail "ILCRC_WORKERS=1 in docker/.env did not reach the service"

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
    ready = json.loads(get("/api/ready")[1])
    assert ready["status"] == "ready", ready
    metrics = get("/metrics")[1].decode()
    assert 'ilcrc_runs{status="done"}' in metrics, metrics[:500]
    print(f"dashboard: {status}, {len(page)} bytes; health: {health}; ready: {ready}")
    with urllib.request.urlopen(viewer_base + "/", timeout=20) as r:
        page = r.read()
        assert r.status == 200 and b"<html" in page.lower(), (r.status, page[:200])
        print(f"3D view: {r.status}, {len(page)} bytes")
PY
}
base_url=http://127.0.0.1:$PORT

step "a run through the API"
run_id=$(api "$base_url" "$token" submit) || fail "the run"
api "$base_url" "$token" find "$run_id"

step "the dashboard, readiness, metrics and the 3D view"
api "$base_url" "$token" pages "http://127.0.0.1:$VIEWER_PORT" || fail "the pages"

step "restart the stack (down, up): the run is kept in the volume"
$COMPOSE down >"$work/down.log" 2>&1 || { cat "$work/down.log"; fail "compose down"; }
[ -z "$(podman ps -a -q --filter "label=com.docker.compose.project=$PROJECT")" ] || fail "containers left after down"
up
api "$base_url" "$token" find "$run_id" || fail "the run after the restart"

step "backup, delete the run, restore (README: backup, restore)"
if [ "$POSTGRES" = 1 ]; then
  readme postgres-backup 2>"$work/backup.log" || { cat "$work/backup.log"; fail "the backup"; }
  echo "pg_dump: $(stat -c %s ilcrc.dump) bytes"
else
  readme backup 2>"$work/backup.log" || { cat "$work/backup.log"; fail "the backup"; }
  echo "backup: $(tar -tf ilcrc-backup.tar | tr '\n' ' ')($(stat -c %s ilcrc-backup.tar) bytes)"
fi
api "$base_url" "$token" delete "$run_id"
up_at=$SECONDS
if [ "$POSTGRES" = 1 ]; then readme postgres-restore; else readme restore; fi >"$work/restore.log" 2>&1 \
  || { cat "$work/restore.log"; fail "the restore"; }
wait_healthy 180
api "$base_url" "$token" find "$run_id" || fail "the run after the restore"

step "a rebuild after a one-line source edit (README: build)"
echo "# edited by scripts/container-test.sh" >>backend/ilcrc/service/__init__.py
started=$SECONDS
readme build >"$work/rebuild.log" 2>&1 || { tail -30 "$work/rebuild.log"; fail "the rebuild"; }
echo "rebuilt in $((SECONDS - started))s (load $(cut -d' ' -f1-3 /proc/loadavg))"

#!/usr/bin/env bash
# Build the lab images (docker/Dockerfile; with `postgres`, docker/postgres too) from the settings in docker/.env,
# with podman or docker, so that `compose up -d` then runs them without building:
#
#   bash scripts/image.sh             # the service's image, ILCRC_IMAGE (default localhost/ilcrc:latest)
#   bash scripts/image.sh postgres    # and the PostgreSQL image, ILCRC_POSTGRES_IMAGE (localhost/ilcrc-postgres:latest)
#
# From docker/.env (each optional):
#   ILCRC_BASE     the base of both images. Unset: the official python:3.11-slim (by digest) from a registry;
#                  localhost/ilcrc-base:bookworm: made here from Debian's packages by scripts/base-image.sh
#                  if it does not exist yet (no registry needed)
#   ILCRC_PIP_CA   a CA bundle for pip, where a proxy intercepts TLS: passed as a build secret, kept in no layer
#   ILCRC_ENGINE   podman (default when installed) or docker
# podman builds in docker format, which keeps the image's HEALTHCHECK (the OCI format has none).
set -euo pipefail
cd "$(dirname "$0")/.."

setting() {  # the last NAME=value line of docker/.env, without comments or quotes; empty if unset
  [ -f docker/.env ] || return 0
  sed -n "s/^[[:space:]]*$1=//p" docker/.env | tail -1 | sed "s/[[:space:]]*#.*$//; s/^[\"']//; s/[\"']$//"
}

engine=$(setting ILCRC_ENGINE)
engine=${engine:-$(command -v podman >/dev/null && echo podman || echo docker)}
base=$(setting ILCRC_BASE)
image=$(setting ILCRC_IMAGE)
image=${image:-localhost/ilcrc:latest}
pg_image=$(setting ILCRC_POSTGRES_IMAGE)
pg_image=${pg_image:-localhost/ilcrc-postgres:latest}
ca=$(setting ILCRC_PIP_CA)

build=("$engine" build)
[ "$engine" = podman ] && build+=(--format docker)
if [ -n "$base" ]; then
  case "$base" in
    localhost/ilcrc-base:*) ILCRC_BASE_IMAGE=$base ENGINE=$engine bash scripts/base-image.sh ;;
  esac
  build+=(--build-arg "BASE=$base")
fi
if [ -n "$ca" ]; then
  [ -r "$ca" ] || { echo "ILCRC_PIP_CA=$ca in docker/.env is not a readable file" >&2; exit 2; }
  build+=(--secret "id=pip-ca,src=$ca")
fi

started=$SECONDS
"${build[@]}" -f docker/Dockerfile -t "$image" .
echo "built $image in $((SECONDS - started)) s"
if [ "${1:-}" = postgres ]; then
  "${build[@]}" -t "$pg_image" docker/postgres
  echo "built $pg_image"
fi

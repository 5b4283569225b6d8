#!/usr/bin/env bash
# Build a Debian base image (python3 + venv) from Debian's packages alone, for machines that reach no
# container registry, and tag it for `podman build --build-arg BASE=...` (docker/Dockerfile).
#
#   bash scripts/base-image.sh            # tags localhost/ilcrc-base:bookworm unless it exists
#
# Options (environment):
#   ILCRC_BASE_IMAGE   tag to create (default localhost/ilcrc-base:bookworm)
#   DEBIAN_SUITE       Debian release (default bookworm: Python 3.11, as the project requires)
#   DEBIAN_MIRROR      Debian mirror URL (default: the first one in this machine's apt sources)
#   ENGINE             podman or docker (default podman)
#   REBUILD=1          rebuild even if the tag exists
set -euo pipefail

TAG=${ILCRC_BASE_IMAGE:-localhost/ilcrc-base:bookworm}
SUITE=${DEBIAN_SUITE:-bookworm}
ENGINE=${ENGINE:-podman}

if [ "${REBUILD:-0}" != 1 ] && "$ENGINE" image exists "$TAG" 2>/dev/null; then
  echo "base image $TAG exists (REBUILD=1 to rebuild)"
  exit 0
fi

SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
need=()
command -v debootstrap >/dev/null || need+=(debootstrap)
command -v "$ENGINE" >/dev/null || need+=("$ENGINE")
if [ "${#need[@]}" -gt 0 ]; then
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
fi

mirror=${DEBIAN_MIRROR:-}
if [ -z "$mirror" ]; then
  # deb822 sources first (Debian 12+), then the one-line format
  mirror=$(awk '/^URIs:/{print $2; exit}' /etc/apt/sources.list.d/*.sources 2>/dev/null || true)
  [ -n "$mirror" ] || mirror=$(awk '$1=="deb"{for(i=2;i<=NF;i++) if($i ~ /^https?:/){print $i; exit}}' \
    /etc/apt/sources.list /etc/apt/sources.list.d/*.list 2>/dev/null | head -1 || true)
fi
[ -n "$mirror" ] || { echo "no Debian mirror found in the apt sources: set DEBIAN_MIRROR" >&2; exit 1; }

rootfs=$(mktemp -d)
trap '$SUDO rm -rf "$rootfs"' EXIT
echo "debootstrap $SUITE from $mirror (a few minutes)"
# minbase: apt and dpkg but no init, man pages or editors; ca-certificates for pip over TLS
$SUDO debootstrap --variant=minbase --include=python3,python3-venv,ca-certificates "$SUITE" "$rootfs" "$mirror" \
  >"$rootfs.log" 2>&1 || { tail -20 "$rootfs.log" >&2; rm -f "$rootfs.log"; exit 1; }
rm -f "$rootfs.log"
# what an image need not carry: package caches, lists (apt-get update refreshes them), docs
$SUDO rm -rf "$rootfs"/var/cache/apt/archives/*.deb "$rootfs"/var/lib/apt/lists/* \
  "$rootfs"/usr/share/doc/* "$rootfs"/usr/share/man/* "$rootfs"/usr/share/locale/*
$SUDO tar -C "$rootfs" -c . | "$ENGINE" import \
  --change 'ENV LANG=C.UTF-8' --change 'CMD ["/bin/bash"]' - "$TAG" >/dev/null
echo "tagged $TAG ($("$ENGINE" image inspect --format '{{.Size}}' "$TAG" | awk '{printf "%d MB", $1/1e6}'))"

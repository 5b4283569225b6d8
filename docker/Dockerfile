# The lab image of ilcrc: `ilcrc serve` on 0.0.0.0 (API + dashboard :8000, 3D view :8080), runs in /data.
#   bash scripts/image.sh                 (reads docker/.env: ILCRC_BASE, ILCRC_IMAGE, ILCRC_PIP_CA; podman or docker)
#   podman build --build-arg BASE=localhost/ilcrc-base:bookworm -f docker/Dockerfile -t localhost/ilcrc .
# It installs only the hashed pins of requirements.lock, so a build needs no resolver, and the
# dependency layer is cached until a lock file changes: a source edit rebuilds the last layers only.

# Any Debian-like image with python3 (3.11+) and its venv module. The digest is of the official
# python:3.11.10-slim-bookworm as published by Renovate-maintained pins elsewhere; it was not checked
# against the registry from here (none reachable), so check it with `docker buildx imagetools inspect`.
ARG BASE=python:3.11.10-slim-bookworm@sha256:5148c0e4bbb64271bca1d3322360ebf4bfb7564507ae32dd639322e4952a6b16

FROM ${BASE} AS deps
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_ONLY_BINARY=:all: PIP_NO_INPUT=1
# /opt/venv is what the image runs; /opt/build holds the build backend only, so it is not shipped
RUN python3 -m venv /opt/venv && python3 -m venv /opt/build
COPY requirements.lock requirements-build.lock /tmp/lock/
# The optional secret pip-ca is a CA bundle for a network that intercepts TLS (--secret id=pip-ca,src=FILE);
# it is used for the download only, and not kept in any layer.
RUN --mount=type=secret,id=pip-ca \
    if [ -s /run/secrets/pip-ca ]; then export PIP_CERT=/run/secrets/pip-ca; fi \
 && /opt/venv/bin/pip install --require-hashes --no-deps -r /tmp/lock/requirements.lock \
 && /opt/build/bin/pip install --require-hashes --no-deps -r /tmp/lock/requirements-build.lock

# The source after the dependencies: editing it does not re-download them.
FROM deps AS wheel
WORKDIR /src
COPY pyproject.toml README.md ./
COPY backend ./backend
COPY web ./web
COPY alembic ./alembic
# A real wheel (not editable): the dashboard and the migrations travel inside the package.
RUN /opt/build/bin/pip wheel --no-deps --no-build-isolation --wheel-dir /tmp/dist .

FROM ${BASE}
RUN useradd --create-home --uid 1000 --user-group ilcrc \
 && mkdir /data /opt/numba-cache && chown ilcrc:ilcrc /data /opt/numba-cache
# Two layers: the dependencies (cached until a lock file changes), then ilcrc alone (~1 MB per source edit).
COPY --from=deps /opt/venv /opt/venv
# COPY, not a bind mount from the stage: podman 4's cache does not see a changed mount and reuses the layer.
COPY --from=wheel /tmp/dist /tmp/dist
RUN /opt/venv/bin/pip install --no-index --no-deps --no-cache-dir --disable-pip-version-check /tmp/dist/ilcrc-*.whl \
 && /opt/venv/bin/pip check --disable-pip-version-check && rm -rf /tmp/dist
# Configuration is the service's own settings (ILCRC_*, README "Lab deployment"); no command override.
# The token is not set here: off loopback `ilcrc serve` refuses to start without ILCRC_API_TOKEN.
ENV PATH=/opt/venv/bin:$PATH \
    PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    ILCRC_HOST=0.0.0.0 \
    ILCRC_PORT=8000 \
    ILCRC_VIEWER_PORT=8080 \
    ILCRC_DATABASE_URL=sqlite:////data/ilcrc.db \
    ILCRC_SOLUTIONS_DIR=/data/solutions \
    NUMBA_CACHE_DIR=/opt/numba-cache
USER 1000:1000
# numba's kernels compiled into the image, as the user that runs them: numba takes a cache directory only
# where it can write, so a root-owned one beside the installed modules would be skipped at run time
RUN python3 -m ilcrc.engine.warm_up
WORKDIR /data
VOLUME ["/data"]
EXPOSE 8000 8080
# Readiness, not liveness: healthy while the database answers and the workers run (/api/ready: 503 otherwise,
# with the reason). Kept by docker and by `podman build --format docker` (the OCI format has no HEALTHCHECK).
HEALTHCHECK --interval=30s --timeout=5s --start-period=60s --retries=3 \
  CMD ["python3", "-c", "import os, urllib.request; urllib.request.urlopen('http://127.0.0.1:%s/api/ready' % os.environ.get('ILCRC_PORT', '8000'), timeout=4)"]
CMD ["ilcrc", "serve"]

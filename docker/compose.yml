# Lab deployment of ilcrc (README "Lab deployment"): the API and dashboard, the 3D view, runs in a volume.
#   cp docker/.env.example docker/.env    # then set ILCRC_API_TOKEN in it
#   podman-compose -f docker/compose.yml up -d                          (or docker compose ...)
#   ... --profile postgres up -d                                        (PostgreSQL instead of SQLite)
#   ... --profile dask up -d --scale worker=4                           (runs on a Dask cluster: set
#                                                    ILCRC_DASK_SCHEDULER=tcp://scheduler:8786 in .env)
# Compose reads docker/.env (beside this file) for the ${...} below, and the service gets every line of it
# (env_file): any setting of docs/settings.md works in the container as it does outside.
# Both ports are published on 127.0.0.1 unless ILCRC_PUBLISH says otherwise (README "Who may use the service").
name: ilcrc

x-base: &base
  # the base image of both builds: a registry's python:3.11-slim by default, or scripts/base-image.sh's
  BASE: ${ILCRC_BASE:-python:3.11.10-slim-bookworm@sha256:5148c0e4bbb64271bca1d3322360ebf4bfb7564507ae32dd639322e4952a6b16}

services:
  ilcrc:
    image: ${ILCRC_IMAGE:-localhost/ilcrc:latest}
    build: &build
      context: ..
      dockerfile: docker/Dockerfile
      args: *base
    # the same port numbers inside and out: the dashboard finds the 3D view by the port /api/health names
    ports:
      - "${ILCRC_PUBLISH:-127.0.0.1}:${ILCRC_PORT:-8000}:${ILCRC_PORT:-8000}"
      - "${ILCRC_PUBLISH:-127.0.0.1}:${ILCRC_VIEWER_PORT:-8080}:${ILCRC_VIEWER_PORT:-8080}"
    volumes:
      - ilcrc-data:/data
    # every setting in .env reaches the service (the lines below take precedence: they need compose's defaults)
    env_file: .env
    environment:
      # the service listens on 0.0.0.0 inside its container, so it needs the token even when published on loopback
      ILCRC_API_TOKEN: ${ILCRC_API_TOKEN:?set ILCRC_API_TOKEN in docker/.env (docker/.env.example says how)}
      ILCRC_PORT: ${ILCRC_PORT:-8000}
      ILCRC_VIEWER_PORT: ${ILCRC_VIEWER_PORT:-8080}
      ILCRC_DATABASE_URL: ${ILCRC_DATABASE_URL:-sqlite:////data/ilcrc.db}
    # A failed start (a database a newer ilcrc migrated, a bad setting: exit status 2) is tried again a few
    # times, not forever; the service itself waits ILCRC_DATABASE_WAIT_S for a database still starting.
    # (docker starts on-failure containers again only when they fail, not when its daemon starts: after a
    # reboot, `up -d`, or a systemd unit.)
    restart: on-failure:5
    # longer than the service's own stop: requests get shutdown_grace_s (3 s), event streams end at once
    stop_grace_period: 15s

  postgres:
    profiles: [postgres]
    image: ${ILCRC_POSTGRES_IMAGE:-localhost/ilcrc-postgres:latest}
    build:
      context: postgres
      args: *base
    # not published: only the service reaches it, on the compose network
    volumes:
      - ilcrc-postgres:/var/lib/postgresql/data
    environment:
      POSTGRES_USER: ilcrc
      POSTGRES_DB: ilcrc
      POSTGRES_PASSWORD: ${ILCRC_POSTGRES_PASSWORD:-}
    restart: unless-stopped
    stop_grace_period: 30s

  # Dask: the scheduler and its workers, from the service's image. Neither is published: Dask's protocol
  # carries pickled code, so only the compose network reaches them (the service and the workers).
  scheduler:
    profiles: [dask]
    image: ${ILCRC_IMAGE:-localhost/ilcrc:latest}
    build: *build
    command: ["dask", "scheduler", "--host", "0.0.0.0", "--port", "8786", "--dashboard-address", "127.0.0.1:8787"]
    healthcheck:
      test: ["CMD", "python3", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8787/health', timeout=4)"]
      interval: 30s
      timeout: 5s
      start_period: 30s
      retries: 3
    restart: unless-stopped
    stop_grace_period: 15s

  # one run at a time per worker container, warm between runs: `--scale worker=N`; they compute and return
  # results, the service alone stores them (no database volume here)
  worker:
    profiles: [dask]
    image: ${ILCRC_IMAGE:-localhost/ilcrc:latest}
    build: *build
    command: ["dask", "worker", "tcp://scheduler:8786", "--nthreads", "1", "--dashboard-address", "127.0.0.1:8788"]
    depends_on:
      scheduler:
        condition: service_healthy
    volumes:
      - ilcrc-solutions:/data
    environment:
      ILCRC_SOLUTIONS: /data/solutions  # Riccati solutions shared by the workers (engine/riccati/solutions.py)
    healthcheck:
      test: ["CMD", "python3", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8788/health', timeout=4)"]
      interval: 30s
      timeout: 5s
      start_period: 30s
      retries: 3
    restart: unless-stopped
    stop_grace_period: 15s

volumes:
  ilcrc-data:
  ilcrc-postgres:
  ilcrc-solutions:

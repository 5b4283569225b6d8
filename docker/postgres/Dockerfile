# PostgreSQL for the compose profile `postgres`, from Debian's packages on the same base as the service
# image, so that it builds where no container registry is reachable (the base needs apt and a mirror).
ARG BASE=python:3.11.10-slim-bookworm@sha256:5148c0e4bbb64271bca1d3322360ebf4bfb7564507ae32dd639322e4952a6b16
FROM ${BASE}
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends postgresql \
 && rm -rf /var/lib/apt/lists/* \
 && mkdir -p /var/lib/postgresql/data /var/run/postgresql \
 && chown -R postgres:postgres /var/lib/postgresql /var/run/postgresql
COPY --chmod=755 entrypoint.sh /usr/local/bin/ilcrc-postgres
# a folder inside the volume, so that the first start can build it aside and move it in
ENV PGDATA=/var/lib/postgresql/data/cluster
USER postgres
VOLUME ["/var/lib/postgresql/data"]
EXPOSE 5432
# a fast shutdown (SIGTERM would wait for the service to disconnect first)
STOPSIGNAL SIGINT
HEALTHCHECK --interval=10s --timeout=5s --start-period=30s --retries=5 CMD ["pg_isready", "-h", "127.0.0.1", "-q"]
CMD ["ilcrc-postgres"]

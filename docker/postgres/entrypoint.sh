#!/bin/sh
# Initialise the cluster on first start (database POSTGRES_DB, owner POSTGRES_USER, password
# POSTGRES_PASSWORD, password logins over TCP; the socket, reachable only inside the container, trusts
# its users, so that `pg_dump -U ilcrc` works from `compose exec`), then run PostgreSQL in the foreground.
set -eu
: "${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}"
user=${POSTGRES_USER:-ilcrc}
db=${POSTGRES_DB:-ilcrc}
bin=$(ls -d /usr/lib/postgresql/*/bin | sort -V | tail -1)
export PATH="$bin:$PATH"
if [ ! -s "$PGDATA/PG_VERSION" ]; then
  # built beside PGDATA and moved into place at the end, so an interrupted first start leaves no half cluster
  tmp=$PGDATA.init
  rm -rf "$tmp"
  pw=$(mktemp)
  printf '%s\n' "$POSTGRES_PASSWORD" >"$pw"
  initdb -D "$tmp" -U "$user" --pwfile="$pw" -E UTF8 --auth-local=trust --auth-host=scram-sha-256 >/dev/null
  rm -f "$pw"
  echo "listen_addresses = '*'" >>"$tmp/postgresql.conf"
  echo "host all all all scram-sha-256" >>"$tmp/pg_hba.conf"
  # single-user mode: no socket, no login, no server for anyone to reach before the database exists
  echo "CREATE DATABASE \"$db\" OWNER \"$user\"" | postgres --single -D "$tmp" -j template1 >/dev/null
  mv "$tmp" "$PGDATA"
  echo "initialised database $db (owner $user) in $PGDATA"
fi
exec postgres -D "$PGDATA"

#!/bin/sh
# Initialise the cluster on first start (database POSTGRES_DB, owner POSTGRES_USER, password
# POSTGRES_PASSWORD, password logins over TCP only), then run PostgreSQL in the foreground.
set -eu
: "${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}"
user=${POSTGRES_USER:-ilcrc}
db=${POSTGRES_DB:-ilcrc}
bin=$(ls -d /usr/lib/postgresql/*/bin | sort -V | tail -1)
export PATH="$bin:$PATH"
if [ ! -s "$PGDATA/PG_VERSION" ]; then
  pw=$(mktemp)
  printf '%s\n' "$POSTGRES_PASSWORD" >"$pw"
  initdb -D "$PGDATA" -U "$user" --pwfile="$pw" -E UTF8 --auth-local=peer --auth-host=scram-sha-256 >/dev/null
  rm -f "$pw"
  echo "listen_addresses = '*'" >>"$PGDATA/postgresql.conf"
  echo "host all all all scram-sha-256" >>"$PGDATA/pg_hba.conf"
  # a private start on the socket only, to create the database
  pg_ctl -D "$PGDATA" -w -o "-c listen_addresses=''" start >/dev/null
  createdb -h /var/run/postgresql -U "$user" "$db"
  pg_ctl -D "$PGDATA" -w -m fast stop >/dev/null
  echo "initialised database $db (owner $user) in $PGDATA"
fi
exec postgres -D "$PGDATA"

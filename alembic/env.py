"""Alembic environment: one metadata (ilcrc.service.models), batch mode so SQLite can alter tables.

The connection is the app's when the service upgrades itself on start; from the command line it is
`-x url=...`, else ILCRC_DATABASE_URL, else the service's default SQLite file.
"""

from __future__ import annotations

from alembic import context
from sqlalchemy import Connection

from ilcrc.service.db import make_engine, migration_connection
from ilcrc.service.models import Base
from ilcrc.service.settings import Settings

config = context.config
target_metadata = Base.metadata


def _configure(connection: Connection) -> None:
    context.configure(connection=connection, target_metadata=target_metadata, render_as_batch=True)
    with context.begin_transaction():
        context.run_migrations()


def run_online() -> None:
    connection = config.attributes.get("connection")
    if connection is not None:
        _configure(connection)
        return
    url = context.get_x_argument(as_dictionary=True).get("url") or Settings().database_url
    engine = make_engine(url)
    with engine.connect() as connection, migration_connection(connection):
        _configure(connection)
    engine.dispose()


if context.is_offline_mode():
    raise SystemExit("ilcrc migrations run online only (against a database)")
run_online()

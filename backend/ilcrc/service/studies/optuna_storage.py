"""Where the tunings' Optuna studies live: Optuna's RDB storage beside the service's own tables, never among
them.

Optuna's RDBStorage creates tables named `studies`, `trials`, `alembic_version`, `version_info` ... in
the database's default namespace; the service already has a `trials` table and its own
`alembic_version`, so sharing that namespace would corrupt both. So:

- PostgreSQL: the service's database, with Optuna's tables in their own schema `SCHEMA` (created if
  missing), which is alone on the search path of Optuna's connections;
- SQLite (no schemas): a file beside the service's, `<name>.optuna<suffix>` (`ilcrc.db` -> `ilcrc.optuna.db`);
- an in-memory SQLite database: Optuna's in-memory storage (nothing of either outlives the process).
"""

from __future__ import annotations

from pathlib import Path

import optuna
from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url

__all__ = ["SCHEMA", "optuna_storage", "optuna_url"]

SCHEMA = "ilcrc_optuna"
"""The PostgreSQL schema of Optuna's tables."""


def optuna_url(database_url: str) -> str | None:
    """The URL of Optuna's storage for the service's `database_url`: the same URL on PostgreSQL (the
    schema is chosen per connection), the sibling file on SQLite; None for an in-memory SQLite database."""
    url = make_url(database_url)
    if not url.drivername.startswith("sqlite"):
        return database_url
    if not url.database or url.database == ":memory:":
        return None
    path = Path(url.database)
    return url.set(database=str(path.with_name(f"{path.stem}.optuna{path.suffix}"))).render_as_string(
        hide_password=False
    )


def optuna_storage(database_url: str) -> optuna.storages.BaseStorage:
    """Optuna's storage for the service's `database_url` (see the module docstring); on PostgreSQL the
    schema is created first if missing."""
    url = optuna_url(database_url)
    if url is None:
        return optuna.storages.InMemoryStorage()
    if make_url(url).drivername.startswith("sqlite"):
        return optuna.storages.RDBStorage(url, engine_kwargs={"connect_args": {"timeout": 30}})
    engine = create_engine(url)
    try:
        with engine.begin() as connection:
            connection.execute(text(f"CREATE SCHEMA IF NOT EXISTS {SCHEMA}"))
    finally:
        engine.dispose()
    options = {"connect_args": {"options": f"-csearch_path={SCHEMA}"}, "pool_pre_ping": True}
    return optuna.storages.RDBStorage(url, engine_kwargs=options)

"""Every store the service writes, in one list (`stores`): what a backup must copy and what a restore puts back.

- the runs database (`database_url`): a SQLite file, or a database on a server (PostgreSQL);
- the tunings' Optuna studies (`studies.optuna_storage`): on SQLite a file beside the database
  (`ilcrc.optuna.db`), on a server a schema of the same database;
- the remembered Riccati solutions (`solution_store`): a folder of files, a cache (safe to lose: a run
  without them computes them again).

The order is the order to copy them in: the runs database before Optuna's, so that a copy taken while a
tuning runs never has an evaluation whose Optuna trial is missing (Optuna's copy may be ahead instead: the
tuner tells a finished trial nothing twice and evaluates a trial it finds unstored).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from pathlib import Path

from .db import sqlite_path
from .settings import Settings
from .studies.optuna_storage import optuna_url

__all__ = ["Store", "StoreKind", "stores"]


class StoreKind(enum.StrEnum):
    sqlite = "sqlite"  # a SQLite file: copied with SQLite's online backup
    folder = "folder"  # plain files: copied as they are
    server = "server"  # inside a database server: its own dump tool (pg_dump) copies it


@dataclass(frozen=True)
class Store:
    """One store: `name` is its file or folder in a backup, `path` where the service keeps it (None on a
    server), `what` what it holds."""

    name: str
    kind: StoreKind
    path: Path | None
    what: str


def stores(settings: Settings) -> list[Store]:
    """The service's stores for these settings, in the order to copy them (module docstring)."""
    database = sqlite_path(settings.database_url)
    optuna = optuna_url(settings.database_url)
    optuna_file = None if optuna is None else sqlite_path(optuna)
    out = []
    if database is not None:
        out.append(Store(database.name, StoreKind.sqlite, database, "the runs, sweeps and tunings"))
    else:
        out.append(Store("database", StoreKind.server, None, "the runs, sweeps and tunings"))
    if optuna_file is not None:
        out.append(Store(optuna_file.name, StoreKind.sqlite, optuna_file, "the tunings' Optuna studies"))
    elif optuna is not None:
        out.append(Store("optuna", StoreKind.server, None, "the tunings' Optuna studies (schema ilcrc_optuna)"))
    solutions = settings.solution_store()
    out.append(Store("solutions", StoreKind.folder, solutions, "remembered Riccati solutions (a cache)"))
    return out

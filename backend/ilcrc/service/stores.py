"""Every store the service writes, named in one place (`stores`), so that a backup (`ilcrc backup`) covers them all.

- the database of `database_url` (runs, their signals, sweeps and tunings with every point and what each
  tuning's sampler was told). It is the service's whole state: a tuning's Optuna study is rebuilt from it
  (`studies.tpe`), nothing of it is kept elsewhere. A SQLite file is written with its `-wal` and `-shm`
  beside it: it is copied with SQLite's online backup (`service/backup.py`), never as the file alone while
  the service runs; a database on a server (PostgreSQL) with its own dump tool (`pg_dump`).
- `solutions`: remembered Riccati solutions (`engine.solutions`) that the workers share, a folder of files.
  A cache: runs give the same numbers without it (a design then costs its Riccati solve again).

Before revision 0009 tunings kept their Optuna studies apart (`<name>.optuna.db` beside a SQLite file, the
schema `ilcrc_optuna` on PostgreSQL); those are no longer written or read.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from pathlib import Path

from .db import sqlite_path
from .settings import Settings

__all__ = ["Store", "StoreKind", "stores"]


class StoreKind(enum.StrEnum):
    sqlite = "sqlite"  # a SQLite file: copied with SQLite's online backup
    folder = "folder"  # plain files of a cache: copied as they are, less those the service removes meanwhile
    server = "server"  # inside a database server: its own dump tool (pg_dump) copies it


@dataclass(frozen=True)
class Store:
    """One store: `name` is its file or folder in a backup, `path` where the service keeps it (None on a
    server), `what` what it holds."""

    name: str
    kind: StoreKind
    path: Path | None
    what: str

    @property
    def paths(self) -> list[Path]:
        """The files or folder on this machine that make up the store (a SQLite file with its `-wal` and
        `-shm`; none for a database server)."""
        if self.path is None:
            return []
        if self.kind is StoreKind.sqlite:
            return [
                self.path,
                self.path.with_name(self.path.name + "-wal"),
                self.path.with_name(self.path.name + "-shm"),
            ]
        return [self.path]


def stores(settings: Settings) -> list[Store]:
    """Everything the service with `settings` writes (see the module docstring), the database first."""
    holds = "the runs with their signals, sweeps and tunings with their points: the service's whole state"
    database = sqlite_path(settings.database_url)
    return [
        Store("database", StoreKind.server, None, holds)
        if database is None
        else Store(database.name, StoreKind.sqlite, database, holds),
        Store(
            "solutions",
            StoreKind.folder,
            settings.solution_store(),
            "remembered Riccati solutions the workers share (a cache: runs are the same without it)",
        ),
    ]

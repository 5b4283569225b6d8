"""Every store the service writes, named in one place, so that a backup (`ilcrc backup`) covers them all.

- `database`: the database of `database_url` (runs, their signals, sweeps and tunings with every point and
  what each tuning's sampler was told). It is the service's whole state: a tuning's Optuna study is rebuilt
  from it (`studies.tpe`), nothing of it is kept elsewhere. A SQLite file is written with its `-wal` and
  `-shm` beside it: copy it with SQLite's online backup (`sqlite3 ilcrc.db ".backup copy.db"`), not the
  file alone while the service runs; PostgreSQL with `pg_dump`.
- `solutions`: remembered Riccati solutions (`engine.solutions`) that the workers share. A cache: runs give
  the same numbers without it (a design then costs its Riccati solve again), so a backup may leave it out.

Before revision 0009 tunings kept their Optuna studies apart (`<name>.optuna.db` beside a SQLite file, the
schema `ilcrc_optuna` on PostgreSQL); those are no longer written or read.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sqlalchemy.engine import make_url

from .settings import Settings

__all__ = ["Store", "stores"]


@dataclass(frozen=True)
class Store:
    """One store: its name, where it is (a database URL, or a path), whether the service's state needs it
    (`required`; else a cache it rebuilds), and what it holds."""

    name: str
    location: str
    required: bool
    holds: str

    @property
    def paths(self) -> list[Path]:
        """The files or folder on this machine that make up the store (none for a database server)."""
        if not self.location.startswith("sqlite"):
            return [] if "://" in self.location else [Path(self.location)]
        database = make_url(self.location).database
        if not database or database == ":memory:":
            return []
        file = Path(database)
        return [file, file.with_name(file.name + "-wal"), file.with_name(file.name + "-shm")]


def stores(settings: Settings) -> list[Store]:
    """Everything the service with `settings` writes (see the module docstring)."""
    return [
        Store(
            "database",
            settings.database_url,
            required=True,
            holds="runs with their signals, sweeps and tunings with their points: the service's whole state",
        ),
        Store(
            "solutions",
            str(settings.solution_store()),
            required=False,
            holds="remembered Riccati solutions the workers share (a cache: runs are the same without it)",
        ),
    ]

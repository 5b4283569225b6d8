"""A SQLite file made by old code, on PostgreSQL: its rows copied into a database at the same revision."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from sqlalchemy import MetaData, create_engine, insert, select, text

__all__ = ["copy_to_postgres"]


def copy_to_postgres(source: Path, url: str, tables: Sequence[str]) -> None:
    """Every row of `tables` (parents first) of the SQLite file `source` into the PostgreSQL database `url`,
    which the caller migrated to the file's revision; its id sequences where the old code left them (deleted
    ids included)."""
    reading_engine, writing_engine = create_engine(f"sqlite:///{source}"), create_engine(url)
    old, new = MetaData(), MetaData()
    old.reflect(reading_engine)
    new.reflect(writing_engine)
    with reading_engine.connect() as reading, writing_engine.begin() as writing:
        for table in tables:
            rows = [dict(row._mapping) for row in reading.execute(select(old.tables[table]))]
            if rows:
                writing.execute(insert(new.tables[table]), rows)
        for name, seen in reading.execute(text("SELECT name, seq FROM sqlite_sequence")):
            writing.execute(text("SELECT setval(pg_get_serial_sequence(:t, 'id'), :v)"), {"t": name, "v": seen})
    reading_engine.dispose()
    writing_engine.dispose()

"""`ilcrc backup DIR`: a consistent copy of every store the service writes (`stores.stores`), taken while it
runs, into a new folder that is itself a data folder: `ilcrc serve --db DIR/ilcrc.db` serves it as it was
(its solutions sit where the service looks for them), and restoring is copying the
folder's files back while the service is stopped. `ilcrc backup -` writes the same files as a tar stream to
standard output instead (out of a container: `compose exec -T ilcrc ilcrc backup - > backup.tar`).

A SQLite file is copied with SQLite's online backup (`sqlite3.Connection.backup`, all pages in one step
under a read transaction): a snapshot of one moment, however the service writes meanwhile (WAL mode lets
it). A database on a server is not copied here: PostgreSQL has `pg_dump` (README, "Backup and restore").
`backup.json` in the folder says what was copied, when, and
by which version.
"""

from __future__ import annotations

import contextlib
import json
import shutil
import sqlite3
import tarfile
import tempfile
from datetime import UTC, datetime
from pathlib import Path
from typing import IO, Any

from .. import __version__
from .settings import Settings
from .stores import StoreKind, stores

__all__ = ["MANIFEST", "BackupError", "backup", "backup_tar"]

MANIFEST = "backup.json"


class BackupError(RuntimeError):
    """Why no backup was taken (one line: the folder exists, or the database is on a server)."""


def backup(settings: Settings, target: Path) -> dict[str, Any]:
    """Copy every store into `target` (a folder that must not exist yet); the manifest written there."""
    found = stores(settings)
    on_server = [store for store in found if store.kind is StoreKind.server]
    if on_server:
        raise BackupError(
            "the database is on a server: back it up with its own tool, e.g. "
            "`pg_dump -Fc -f ilcrc.dump DATABASE_URL` for PostgreSQL"
        )
    if target.exists():
        raise BackupError(f"{target} exists: give a new folder, so that no earlier backup is overwritten")
    target.mkdir(parents=True)
    copied = []
    for store in found:
        if store.path is None or not store.path.exists():
            continue  # never written yet (no solution remembered)
        _copy(store.kind, store.path, target / store.name)
        copied.append({"name": store.name, "kind": store.kind.value, "what": store.what, "from": str(store.path)})
    manifest = {
        "ilcrc": __version__,
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "stores": copied,
    }
    (target / MANIFEST).write_text(json.dumps(manifest, indent=1) + "\n")
    return manifest


def backup_tar(settings: Settings, out: IO[bytes]) -> dict[str, Any]:
    """`backup` into a temporary folder, written to `out` as an uncompressed tar of its files (paths relative
    to the folder: extracted into a data folder, they are that folder's stores); the manifest."""
    with tempfile.TemporaryDirectory(prefix="ilcrc-backup-") as scratch:
        folder = Path(scratch) / "backup"
        manifest = backup(settings, folder)
        with tarfile.open(fileobj=out, mode="w|") as tar:
            for entry in sorted(folder.iterdir()):
                tar.add(entry, arcname=entry.name)
    return manifest


def _copy(kind: StoreKind, path: Path, destination: Path) -> None:
    if kind is StoreKind.folder:
        shutil.copytree(path, destination, ignore=shutil.ignore_patterns("*.tmp"), copy_function=_copy_present)
        return
    source = sqlite3.connect(path, timeout=30)
    copy = sqlite3.connect(destination)
    try:
        with copy:
            source.backup(copy)
        copy.execute("PRAGMA journal_mode=DELETE")  # one self-contained file, no -wal beside it
    finally:
        copy.close()
        source.close()


def _copy_present(source: str, destination: str) -> None:
    """A folder store's file, unless the service removed it since the folder was listed: the folder stores are
    caches that the service writes as it runs (a solution is written to a `*.tmp` file, which is left out, and
    renamed; the oldest are trimmed), so what a backup leaves out costs a later design its time only."""
    with contextlib.suppress(FileNotFoundError):
        shutil.copy2(source, destination)

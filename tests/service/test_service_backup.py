"""A backup (`ilcrc backup DIR`'s function) taken while a tuning runs on a real service, restored into a fresh
folder where a new service goes on with the tuning to its end; and what `ilcrc backup` refuses."""

from __future__ import annotations

import io
import json
import shutil
import sqlite3
import subprocess
import sys
import tarfile
import threading
import time
from pathlib import Path

import httpx
import pytest

from ilcrc.service.backup import backup
from ilcrc.service.settings import Settings
from ilcrc.service.stores import StoreKind, stores
from tests.support.api import CLIENT_HEADERS
from tests.support.live_server import live_service, service_env

# backs up and restores SQLite files
# slow, left out of --quick: live services backed up and restored
pytestmark = [pytest.mark.sqlite_file, pytest.mark.slow]

GANTRY = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 100}
SPACE = {"weights.q1": {"log": [0.1, 1000]}, "weights.q2": {"log": [0.01, 1]}}
TUNING = {"spec": GANTRY, "space": SPACE, "evaluations": 6, "startup": 3, "seed": 5}
BACKUPS_BESIDE_WRITES = 200
"""Backups taken while another thread writes and removes files in the solutions folder (before backups left out
what vanished, the first one failed in each of three tries)."""


def _backup(db: Path, target: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "ilcrc", "backup", str(target), "--db", str(db)],
        capture_output=True,
        text=True,
        env=service_env(),
        timeout=120,
    )


def _tuning(api: httpx.Client, tuning_id: int, done, timeout_s: float = 240.0) -> dict:
    deadline = time.monotonic() + timeout_s
    while not done(view := api.get(f"/tunings/{tuning_id}").json()):
        assert time.monotonic() < deadline, f"tuning {tuning_id}: {view['status']} {view['progress']}"
        time.sleep(0.2)
    return view


def test_a_backup_taken_during_a_tuning_restores_and_the_tuning_goes_on(tmp_path: Path):
    db = tmp_path / "lab" / "ilcrc.db"
    with (
        live_service(tmp_path / "lab", workers=1, db_path=db) as svc,
        httpx.Client(base_url=f"{svc.url}/api", timeout=30, headers=CLIENT_HEADERS) as api,
    ):
        created = api.post("/tunings", json=TUNING)
        assert created.status_code == 202, created.text
        tuning_id = created.json()["id"]
        _tuning(api, tuning_id, lambda t: t["progress"]["done"] >= 2)
        backup(Settings.for_sqlite_file(db), tmp_path / "backup")
    with sqlite3.connect(tmp_path / "backup" / "ilcrc.db") as copy:
        (study_id, status) = copy.execute(
            "SELECT id, status FROM studies WHERE kind = 'tuning' AND number = ?", (tuning_id,)
        ).fetchone()
        told = copy.execute(
            "SELECT count(*) FROM study_points WHERE study_id = ? AND state IS NOT NULL", (study_id,)
        ).fetchone()[0]
    assert status == "running" and 2 <= told < 6, "the backup must be taken while the tuning runs"
    manifest = json.loads((tmp_path / "backup" / "backup.json").read_text())
    assert [s["name"] for s in manifest["stores"]] == ["ilcrc.db", "solutions"]
    assert not list((tmp_path / "backup").glob("*-wal")), "a backup file is self-contained"

    fresh = tmp_path / "restored"
    shutil.copytree(tmp_path / "backup", fresh)
    shutil.rmtree(tmp_path / "lab")  # the original is gone: only the backup is left
    with (
        live_service(fresh, workers=1, db_path=fresh / "ilcrc.db") as svc,
        httpx.Client(base_url=f"{svc.url}/api", timeout=30, headers=CLIENT_HEADERS) as api,
    ):
        view = _tuning(api, tuning_id, lambda t: t["status"] != "running")
    assert view["status"] == "done" and view["progress"] == {"done": 6, "total": 6}, view["progress"]
    assert sum(e["state"] == "complete" for e in view["evaluations"]) >= told
    assert len({str(e["params"]) for e in view["evaluations"]}) == 6  # the sampler rebuilt from the copy: none twice


def test_a_solution_written_or_trimmed_during_a_backup_is_left_out(tmp_path: Path):
    """The service writes a solution to a temporary file that it renames, and trims the oldest: a file of the
    folder gone by the time the backup copies it is left out (the folder is a cache), not a failed backup."""
    db = tmp_path / "lab" / "ilcrc.db"
    db.parent.mkdir()
    sqlite3.connect(db).close()
    folder = db.parent / "solutions"
    folder.mkdir()
    (folder / "kept.npz").write_bytes(b"kept")
    stop = threading.Event()

    def write_and_trim() -> None:  # what engine.solutions.save does to the folder, as fast as it can
        while not stop.is_set():
            for name in ("written.tmp", "trimmed.npz"):
                (folder / name).write_bytes(b"x")
                (folder / name).unlink()

    writer = threading.Thread(target=write_and_trim)
    writer.start()
    try:
        for i in range(BACKUPS_BESIDE_WRITES):
            backup(Settings.for_sqlite_file(db), tmp_path / f"backup-{i}")
    finally:
        stop.set()
        writer.join()
    for i in range(BACKUPS_BESIDE_WRITES):
        copied = {path.name for path in (tmp_path / f"backup-{i}" / "solutions").iterdir()}
        assert "kept.npz" in copied and "written.tmp" not in copied, copied


def test_backup_refuses_a_folder_that_exists_and_a_database_on_a_server(tmp_path: Path):
    (tmp_path / "taken").mkdir()
    again = _backup(tmp_path / "ilcrc.db", tmp_path / "taken")
    assert again.returncode == 2 and "exists: give a new folder" in again.stderr
    on_server = subprocess.run(
        [sys.executable, "-m", "ilcrc", "backup", str(tmp_path / "pg")],
        capture_output=True,
        text=True,
        env=service_env({"ILCRC_DATABASE_URL": "postgresql+psycopg://ilcrc@127.0.0.1:1/ilcrc"}),
        timeout=120,
    )
    assert on_server.returncode == 2 and "pg_dump" in on_server.stderr and not (tmp_path / "pg").exists()


def test_the_stores_are_every_place_the_service_writes(tmp_path: Path):
    sqlite = stores(Settings.for_sqlite_file(tmp_path / "lab.db"))
    assert [(s.name, s.kind, s.path) for s in sqlite] == [
        ("lab.db", StoreKind.sqlite, tmp_path / "lab.db"),
        ("solutions", StoreKind.folder, tmp_path / "solutions"),
    ]
    server = stores(Settings(database_url="postgresql+psycopg://u@h/db", solutions_dir=tmp_path / "cache"))
    assert [(s.kind, s.path) for s in server] == [
        (StoreKind.server, None),
        (StoreKind.folder, tmp_path / "cache"),
    ]


def test_backup_to_standard_output_is_a_tar_of_the_same_files(tmp_path: Path):
    """`ilcrc backup -`, as the README takes one out of a container (`compose exec -T ilcrc ilcrc backup -`)."""
    db = tmp_path / "lab.db"
    with sqlite3.connect(db) as connection:
        connection.execute("CREATE TABLE runs (id INTEGER PRIMARY KEY, name TEXT)")
        connection.execute("INSERT INTO runs (name) VALUES ('kept')")
    (tmp_path / "solutions").mkdir()
    (tmp_path / "solutions" / "a.npz").write_bytes(b"solution")
    streamed = subprocess.run(
        [sys.executable, "-m", "ilcrc", "backup", "-", "--db", str(db)],
        capture_output=True,
        env=service_env(),
        timeout=120,
    )
    assert streamed.returncode == 0, streamed.stderr
    out = tmp_path / "restored"
    with tarfile.open(fileobj=io.BytesIO(streamed.stdout)) as tar:
        assert sorted(tar.getnames()) == ["backup.json", "lab.db", "solutions", "solutions/a.npz"]
        tar.extractall(out, filter="data")
    with sqlite3.connect(out / "lab.db") as copy:
        assert copy.execute("SELECT name FROM runs").fetchall() == [("kept",)]
    assert (out / "solutions" / "a.npz").read_bytes() == b"solution"
    assert b"lab.db: the runs" in streamed.stderr

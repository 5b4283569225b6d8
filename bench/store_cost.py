"""What storing a finished run costs: the outcome built from the engine's result, the write transaction, and the
database's bytes per run, for the gantry's default run (three axes, 200 trials, N = 200).

    .venv/bin/python bench/store_cost.py                 # a temp SQLite file
    .venv/bin/python bench/store_cost.py --runs 20 --url postgresql://...   # an empty database of your own

The engine runs the default spec once; its result is stored --runs times as new runs (`outcome_of` then
`repository.store_outcome`, as the service's job writer does, then the write-ahead log's checkpoint the writer
makes after each run where the tree has one: `Sessions.checkpoint`). Printed: the medians of the outcome and the
write, and the bytes the database grew by per run (SQLite: the file after a checkpoint; PostgreSQL: the
tables and their indexes and TOAST), beside the engine's run in this process as the baseline of the same
invocation. Run it on two trees (PYTHONPATH=<tree>/backend) to compare their layouts.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from sqlalchemy import Engine, text

from ilcrc.engine import run
from ilcrc.service import repository as repo
from ilcrc.service.db import make_engine, make_sessions, sqlite_path, upgrade_to_head
from ilcrc.service.outcome import outcome_of
from ilcrc.service.settings import Settings

DEFAULT_SPEC = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}}


def _bytes(engine: Engine) -> int:
    """The database's size: the SQLite file after a checkpoint, or PostgreSQL's tables with indexes and TOAST."""
    path = sqlite_path(str(engine.url))
    with engine.connect() as connection:
        if path is not None:
            connection.exec_driver_sql("PRAGMA wal_checkpoint(TRUNCATE)")
            return path.stat().st_size
        query = "SELECT sum(pg_total_relation_size(relid)) FROM pg_catalog.pg_statio_user_tables"
        return int(connection.execute(text(query)).scalar_one())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--url", help="an empty database (default: a temp SQLite file)")
    args = parser.parse_args()
    print("load average (1, 5, 15 min) at the start: {:.1f} {:.1f} {:.1f}".format(*os.getloadavg()), flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        engine = make_engine(args.url or f"sqlite:///{Path(tmp) / 'store.db'}")
        upgrade_to_head(engine, Settings().migrations_dir)
        sessions = make_sessions(engine)
        started = time.perf_counter()
        result = run(DEFAULT_SPEC)
        engine_s = time.perf_counter() - started
        empty = _bytes(engine)
        outcome_s, write_s = [], []
        for _ in range(args.runs):
            with sessions.write() as session:
                created = repo.create_run(
                    session, spec=DEFAULT_SPEC, scheme=DEFAULT_SPEC["scheme"], trials=result.trials,
                    engine_version=result.engine_version, name="bench", tags=[], notes="",
                )  # fmt: skip
                repo.mark_started(session, run_id=created.id)
                session.commit()
                started = time.perf_counter()
                outcome = outcome_of(result)
                outcome_s.append(time.perf_counter() - started)
                started = time.perf_counter()
                if not repo.store_outcome(session, run_id=created.id, outcome=outcome):
                    raise SystemExit("the run was not running")
                write_s.append(time.perf_counter() - started)
            if hasattr(sessions, "checkpoint"):
                sessions.checkpoint()
        per_run = (_bytes(engine) - empty) / args.runs
        engine.dispose()
    print(f"engine.run in this process (once): {engine_s * 1e3:.1f} ms")
    print(f"outcome_of: {statistics.median(outcome_s) * 1e3:.1f} ms (median of {args.runs})")
    after = "a checkpoint after each" if hasattr(sessions, "checkpoint") else "SQLite's own checkpoints"
    print(
        f"store_outcome (one transaction, {after}): {statistics.median(write_s) * 1e3:.1f} ms (median of {args.runs})"
    )
    print(f"database bytes per run: {per_run / 1e6:.3f} MB")
    print("load average (1, 5, 15 min) at the end: {:.1f} {:.1f} {:.1f}".format(*os.getloadavg()), flush=True)


if __name__ == "__main__":
    main()

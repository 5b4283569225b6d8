"""The body of a worker process: it serves jobs one after another, reporting each over its pipe.

The process stays alive between runs, so the engine stays imported and its in-memory Riccati solutions
(`engine.solutions`) stay at hand; a crash or a hard cancel costs that process only (the pool starts
another).
"""

from __future__ import annotations

import time
from multiprocessing.connection import Connection
from multiprocessing.synchronize import Event
from typing import Any

from pydantic import ValidationError

from ilcrc.engine import Cancelled, EngineError, run

from ..outcome import outcome_of

__all__ = ["PROGRESS_EVERY_S", "run_job", "serve"]

PROGRESS_EVERY_S = 0.02
"""Trials that end within this time of the last report go to the service in one message (every trial
is still reported, in order): a message per trial of a 0.3 ms trial costs the service more than the trial."""


def serve(conn: Connection, stop: Event) -> None:
    """Run each spec that arrives on `conn` (see `run_job`) until the service closes its end."""
    while True:
        try:
            spec = conn.recv()
        except (EOFError, OSError):
            return
        run_job(conn, spec, stop)


def run_job(conn: Connection, spec: dict[str, Any], stop: Event) -> None:
    """Run `spec`; send ("progress", [(k, trials, mse), ...]) as trials end, then one of ("done",
    Outcome), ("failed", msg) or ("cancelled",).

    If the service has gone, the next send fails and the worker ends.
    """
    batch = _Progress(conn)
    try:
        result = run(spec, progress=batch.add, should_stop=stop.is_set)
        batch.flush()
        conn.send(("done", outcome_of(result)))
    except Cancelled:
        batch.flush()
        conn.send(("cancelled",))
    except (EngineError, ValidationError) as exc:
        batch.flush()
        conn.send(("failed", str(exc)))
    except Exception as exc:  # an engine bug fails this run only, with its message
        batch.flush()
        conn.send(("failed", f"{type(exc).__name__}: {exc}"))


class _Progress:
    """Trial reports gathered for at most `PROGRESS_EVERY_S` (the first one goes at once)."""

    def __init__(self, conn: Connection) -> None:
        self.conn = conn
        self.pending: list[tuple[int, int, float]] = []
        self.sent_at = 0.0

    def add(self, k: int, trials: int, mse: float) -> None:
        self.pending.append((k, trials, mse))
        now = time.monotonic()
        if now - self.sent_at >= PROGRESS_EVERY_S:
            self.flush()
            self.sent_at = now

    def flush(self) -> None:
        if self.pending:
            self.conn.send(("progress", self.pending))
            self.pending = []

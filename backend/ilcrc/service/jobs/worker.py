"""The body of a worker process: it serves jobs one after another, reporting each over its pipe.

It first runs `warm_up`, then stays alive between runs, so the engine stays imported and its in-memory
Riccati solutions (`engine.solutions`) stay at hand; a crash or a hard cancel costs that process only
(the pool starts another).
"""

from __future__ import annotations

import logging
import time
from multiprocessing.connection import Connection
from typing import Any, Protocol

from pydantic import ValidationError

from ilcrc.engine import Cancelled, EngineError, RunProblem, run, solutions
from ilcrc.engine.warm_up import WARM_UP, compiled_now

from ..outcome import outcome_of
from .executor import JobCancelled, JobDone, JobEvent, JobFailed

__all__ = ["PROGRESS_EVERY_S", "Sink", "StopFlag", "event_of", "run_job", "serve", "warm_up"]

log = logging.getLogger(__name__)

PROGRESS_EVERY_S = 0.02
"""Trials that end within this time of the last report go to the service in one message (every trial
is still reported, in order): a message per trial of a 0.3 ms trial costs the service more than the trial."""


class Sink(Protocol):
    """Where a job's messages go: the pool's pipe, or a Dask task's events and result (`dask_worker`)."""

    def send(self, obj: Any) -> None: ...


class StopFlag(Protocol):
    """Set when the service asks the job to stop (a multiprocessing or threading Event)."""

    def is_set(self) -> bool: ...


def warm_up() -> None:
    """Run the engine's `warm_up.WARM_UP` once, in memory only, and forget its Riccati solutions: the
    process's first engine calls (BLAS and threadpool set-up, the compiled kernels, the pages of the modules
    the forkserver imported) are paid here, not by the first run a user submits, which stays cold. Kernels
    that had to be compiled (their cache was empty: an install that skipped `python -m ilcrc.engine.warm_up`)
    are logged, with what to do."""
    solutions.use_directory(None)
    started, before = time.monotonic(), compiled_now()
    try:
        outcome_of(run(WARM_UP))
    except Exception:  # only the first run pays for what was not warmed; the worker still serves
        log.exception("a worker's warm-up run failed")
    solutions.forget()
    if compiled := compiled_now() - before:
        log.warning(
            "a worker compiled %d of the engine's kernels (%.0f s): their cache was empty; run "
            "`python -m ilcrc.engine.warm_up` once after installing, so that no start pays for it",
            compiled,
            time.monotonic() - started,
        )


def serve(conn: Connection, stop: StopFlag) -> None:
    """Run each problem that arrives on `conn` (see `run_job`) until the service closes its end."""
    while True:
        try:
            problem = conn.recv()
        except (EOFError, OSError):
            return
        run_job(conn, problem, stop)


def run_job(conn: Sink, problem: RunProblem, stop: StopFlag) -> None:
    """Run the checked `problem` as it is (the service resolved its spec: nothing is parsed again); send
    ("progress", [(k, trials, mse), ...]) as trials end, then one of ("done", Outcome), ("failed", msg) or
    ("cancelled",).

    If the service has gone, the next send fails and the worker ends.
    """
    batch = _Progress(conn)
    try:
        result = run(problem, progress=batch.add, should_stop=stop.is_set)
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

    def __init__(self, conn: Sink) -> None:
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


def event_of(run_id: int, message: tuple[Any, ...]) -> JobEvent:
    """The executor's event for `run_job`'s last message."""
    kind = message[0]
    if kind == "done":
        return JobDone(run_id, message[1])
    if kind == "failed":
        return JobFailed(run_id, message[1])
    return JobCancelled(run_id)

"""The interface a job runner implements (the local process pool today, a distributed engine later)."""

from __future__ import annotations

import enum
import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

from ilcrc.engine import RunProblem

from ..outcome import Outcome

__all__ = [
    "Executor",
    "JobCancelled",
    "JobDone",
    "JobEvent",
    "JobFailed",
    "JobProgress",
    "JobStarted",
    "Priority",
    "deliver",
]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class JobStarted:
    run_id: int


@dataclass(frozen=True)
class JobProgress:
    run_id: int
    trial: int
    trials: int
    mse: float


@dataclass(frozen=True)
class JobDone:
    run_id: int
    outcome: Outcome = field(repr=False)  # megabytes of signals: never in a log line


@dataclass(frozen=True)
class JobFailed:
    run_id: int
    error: str


@dataclass(frozen=True)
class JobCancelled:
    run_id: int


JobEvent = JobStarted | JobProgress | JobDone | JobFailed | JobCancelled
"""What an executor reports; every submitted job ends with exactly one JobDone, JobFailed or JobCancelled."""


class Priority(enum.IntEnum):
    """Which queued job an executor starts first: the higher, then the one submitted first. A run a user
    posted starts before any study's run still queued (fair sharing: `studies.driver`)."""

    study = 0
    interactive = 1


class Executor(Protocol):
    """Runs specs in order of priority, then of submission, at most a fixed number at a time, and reports
    `JobEvent`s."""

    def start(self, on_event: Callable[[JobEvent], None]) -> None:
        """Begin running jobs; `on_event` is called from one background thread, in order per job."""

    def submit(self, run_id: int, problem: RunProblem, *, priority: Priority) -> None:
        """Queue the checked `problem` (`engine.prepare`) as job `run_id`, started after the queued jobs of
        higher or equal `priority`."""

    def cancel(self, run_id: int) -> None:
        """Stop job `run_id` (queued: dropped; running: asked to stop, then terminated); no-op if unknown."""

    def shutdown(self) -> None:
        """Stop every job and the background thread."""

    def problem(self) -> str | None:
        """Why jobs cannot run now (its thread has stopped, its cluster is unreachable), or None (`/api/ready`)."""


def deliver(on_event: Callable[[JobEvent], None], event: JobEvent) -> None:
    """`on_event(event)`, for an executor's thread: a failing handler is logged and must not stop the other jobs."""
    try:
        on_event(event)
    except Exception:
        log.exception("job event handler failed for %s", event)

"""An `Executor` that runs nothing by itself: the test says what each job reports, and when.

It stands in for the process pool in fast in-process API tests (`TestClient(create_app(...))`), so that
the order of events a real pool can produce (progress after a cancel, a result while the database is
locked) is set by the test instead of by timing. Everything else (the app, the job manager, the store,
a real SQLite file) is the service's own.
"""

from __future__ import annotations

import json
import threading
from collections.abc import Callable
from functools import cache
from typing import Any

from ilcrc.engine import RunProblem
from ilcrc.service.jobs import JobDone, JobEvent, Priority
from ilcrc.service.outcome import Outcome, outcome_of

__all__ = ["ScriptedExecutor", "outcome_for"]


class ScriptedExecutor:
    """Records submissions (each problem's spec as its fields were set, JSON, and its priority) and
    cancellations; `report(event)` delivers an event as the pool's thread would."""

    def __init__(self) -> None:
        self.submitted: list[tuple[int, dict[str, Any]]] = []
        self.priorities: dict[int, Priority] = {}
        self.cancelled: list[int] = []
        self._on_event: Callable[[JobEvent], None] | None = None
        self._lock = threading.Lock()

    def start(self, on_event: Callable[[JobEvent], None]) -> None:
        self._on_event = on_event

    def submit(self, run_id: int, problem: RunProblem, *, priority: Priority) -> None:
        self.submitted.append((run_id, problem.spec.model_dump(mode="json", exclude_unset=True)))
        self.priorities[run_id] = priority

    def cancel(self, run_id: int) -> None:
        self.cancelled.append(run_id)

    def shutdown(self) -> None:
        self._on_event = None

    def problem(self) -> str | None:
        return None if self._on_event is not None else "not started"

    def report(self, event: JobEvent) -> None:
        """Deliver `event` (from the calling thread, one at a time, as the pool's single thread does)."""
        assert self._on_event is not None, "the app's lifespan has not started the executor"
        with self._lock:
            self._on_event(event)

    def finish(self, run_id: int) -> None:
        """Report the run done with the engine's real result for its spec."""
        spec = dict(self.submitted)[run_id]
        self.report(JobDone(run_id, outcome_for(spec)))


def outcome_for(spec: dict[str, Any]) -> Outcome:
    """The engine's outcome for `spec` (cached: tests reuse a few small specs)."""
    return _outcome(json.dumps(spec, sort_keys=True))


@cache
def _outcome(spec_json: str) -> Outcome:
    from ilcrc.engine import run

    return outcome_of(run(json.loads(spec_json)))

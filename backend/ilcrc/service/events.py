"""Live run events for the SSE stream: published from the jobs thread, read by async subscribers."""

from __future__ import annotations

import asyncio
import json
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

__all__ = ["SHUTDOWN", "EventHub", "RunEvent"]


@dataclass(frozen=True)
class RunEvent:
    """One server-sent event: `kind` is progress | done | failed | cancelled."""

    kind: str
    data: dict[str, Any]

    @property
    def final(self) -> bool:
        return self.kind != "progress"

    def encode(self) -> str:
        return f"event: {self.kind}\ndata: {json.dumps(self.data)}\n\n"


SHUTDOWN = RunEvent("shutdown", {})
"""Never sent to a client: a stream that gets it ends (the service is stopping; a browser reconnects)."""


class EventHub:
    """Fan-out of run events to subscribers, and the latest progress of each running run."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._subscribers: dict[int, list[tuple[asyncio.AbstractEventLoop, asyncio.Queue[RunEvent]]]] = {}
        self._progress: dict[int, tuple[int, int]] = {}
        self._closed = False

    def close(self) -> None:
        """Give every subscriber, and every later one, `SHUTDOWN` (the service is stopping)."""
        with self._lock:
            self._closed = True
            targets = [entry for entries in self._subscribers.values() for entry in entries]
        for loop, queue in targets:
            loop.call_soon_threadsafe(queue.put_nowait, SHUTDOWN)

    def progress(self, run_id: int) -> tuple[int, int] | None:
        """(trial, trials) of a running run, if any trial has been reported."""
        with self._lock:
            return self._progress.get(run_id)

    def publish(self, run_id: int, event: RunEvent) -> None:
        """Deliver `event` to every subscriber of `run_id` (thread-safe)."""
        with self._lock:
            if event.kind == "progress":
                self._progress[run_id] = (event.data["trial"], event.data["trials"])
            else:
                self._progress.pop(run_id, None)
            targets = list(self._subscribers.get(run_id, ()))
        for loop, queue in targets:
            loop.call_soon_threadsafe(queue.put_nowait, event)

    @contextmanager
    def subscribe(self, run_id: int) -> Iterator[asyncio.Queue[RunEvent]]:
        """A queue of the run's events from now on (call from the event loop)."""
        entry = (asyncio.get_running_loop(), asyncio.Queue[RunEvent]())
        with self._lock:
            self._subscribers.setdefault(run_id, []).append(entry)
            if self._closed:
                entry[1].put_nowait(SHUTDOWN)
        try:
            yield entry[1]
        finally:
            with self._lock:
                self._subscribers[run_id].remove(entry)
                if not self._subscribers[run_id]:
                    del self._subscribers[run_id]

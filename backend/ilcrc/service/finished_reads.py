"""The encoded JSON of what finished runs computed, kept in memory for repeated reads.

A done run's metrics and trial signals never change (ids are never reused, and a run is only ever
deleted), so their response bodies can be encoded once. The dashboard and scripted clients read the
same few runs over and over; encoding a run's metrics anew costs about 5 ms of CPU under the GIL, which
50 concurrent readers turn into seconds of queueing. Callers look the run up first, so a deleted run is
a 404 whatever is cached; `forget` only returns the memory.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

from fastapi.responses import JSONResponse, Response

from .models import Run, RunStatus

__all__ = ["FinishedReads"]


class FinishedReads:
    """A least-recently-used map (run id, what) -> JSON body, at most `max_bytes` of bodies in all."""

    def __init__(self, max_bytes: int) -> None:
        self.max_bytes = max_bytes
        self._bodies: OrderedDict[tuple[int, str], bytes] = OrderedDict()
        self._size = 0
        self._lock = threading.Lock()

    def response(self, run: Run, what: str, read: Callable[[], dict[str, Any]]) -> Response:
        """`read()` as a JSON response; encoded once per (run, what) when the run is done."""
        key = (run.id, what)
        with self._lock:
            body = self._bodies.get(key)
            if body is not None:
                self._bodies.move_to_end(key)
        if body is None:
            body = bytes(JSONResponse(read()).body)
            if run.status == RunStatus.done:
                self._keep(key, body)
        return Response(body, media_type="application/json")

    def forget(self, run_id: int) -> None:
        """Drop every body of `run_id` (after it is deleted)."""
        with self._lock:
            for key in [key for key in self._bodies if key[0] == run_id]:
                self._size -= len(self._bodies.pop(key))

    def _keep(self, key: tuple[int, str], body: bytes) -> None:
        if len(body) > self.max_bytes:
            return
        with self._lock:
            if key in self._bodies:
                return
            self._bodies[key] = body
            self._size += len(body)
            while self._size > self.max_bytes:
                self._size -= len(self._bodies.popitem(last=False)[1])

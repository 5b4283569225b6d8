"""The bridge's measured trials to the service as they finish: one measured run (`POST /api/runs/{design}/measured`),
each trial `PUT` from a thread of its own so that the UDP loop never waits for HTTP, and `finish` when it ends.

A trial that meets a busy service (a connection error, 503, 429) is sent again, with a growing pause, for up to
`patience_s`; the PUT is idempotent (a trial stored already answers `"stored": false`). Any other refusal stops the
recorder, and `failure` says why (the bridge then ends its run).
"""

from __future__ import annotations

import base64
import queue
import threading
import time
from typing import Any

import httpx
import numpy as np

from ilcrc.client import ApiError, Client

__all__ = ["Recorder"]

_RETRY = frozenset({429, 503})
_STOP = object()


class Recorder:
    """`open()` creates the measured run (`run_id`), `add(k, axes, counts)` queues trial k (per axis y (N, m) and u
    (N, p)), `close(ended)` waits for the queue and ends the measured run."""

    def __init__(
        self, client: Client, *, design_run_id: int, trials: int, source: dict[str, Any], patience_s: float = 60.0
    ) -> None:
        self.client, self.patience_s = client, patience_s
        self.design_run_id, self.trials, self.source = design_run_id, trials, source
        self.run_id: int | None = None
        self.failure: str | None = None
        self.stored = 0
        self._queue: queue.Queue[Any] = queue.Queue()
        self._thread = threading.Thread(target=self._send_loop, name="ilcrc-recorder", daemon=True)

    def open(self) -> int:
        """Create the measured run (once: when a rig first speaks); its id."""
        if self.run_id is None:
            created = self._patiently(
                lambda: self.client.open_measured(self.design_run_id, trials=self.trials, source=self.source)
            )
            self.run_id = created["id"]
            self._thread.start()
        return self.run_id

    def add(self, k: int, axes: dict[str, dict[str, np.ndarray]], counts: dict[str, int]) -> None:
        body = {
            "axes": {
                axis: {
                    name: base64.b64encode(np.ascontiguousarray(x, dtype="<f8").tobytes()).decode()
                    for name, x in signals.items()
                }
                for axis, signals in axes.items()
            },
            **counts,
        }
        self._queue.put((k, body))

    def close(self, ended: str) -> dict[str, Any] | None:
        """Send what is queued (within `patience_s`), then end the measured run; its final form, or None if there
        is none (no rig ever spoke) or the service could not be told (`failure` says why)."""
        run_id = self.run_id
        if run_id is None:
            return None
        self._queue.put(_STOP)
        self._thread.join(timeout=self.patience_s + 5)
        try:
            return self._patiently(lambda: self.client.finish_measured(run_id, ended=ended))
        except (ApiError, httpx.HTTPError) as exc:
            self.failure = self.failure or f"the measured run could not be closed: {exc}"
            return None

    def _send_loop(self) -> None:
        while True:
            item = self._queue.get()
            if item is _STOP:
                return
            if self.failure is not None:
                continue
            k, body = item
            try:
                self._patiently(lambda k=k, body=body: self.client.put_measured_trial(self.open(), k, body))
                self.stored = k
            except (ApiError, httpx.HTTPError) as exc:
                self.failure = f"trial {k} was refused by the service: {exc}"

    def _patiently(self, call: Any) -> Any:
        deadline = time.monotonic() + self.patience_s
        pause = 0.05
        while True:
            try:
                return call()
            except ApiError as exc:
                if exc.status not in _RETRY or time.monotonic() > deadline:
                    raise
            except httpx.TransportError:
                if time.monotonic() > deadline:
                    raise
            time.sleep(pause)
            pause = min(2 * pause, 2.0)

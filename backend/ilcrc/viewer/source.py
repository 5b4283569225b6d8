"""Where the viewer reads runs: the contract's `source`, an in-memory one, and a small cache."""

from __future__ import annotations

import collections
import logging
import threading
from collections.abc import Mapping
from typing import Any, Protocol

from ilcrc.engine import RunResult

from .marks import Rigs
from .signals import TrialSignals

log = logging.getLogger(__name__)


class RunSource(Protocol):
    """The viewer's view of the run store (docs/api.md, "Viewer").

    `list_runs()` returns the finished runs as `[{"id", "name", "status", "trials"}]`;
    `trial(run_id, k)` returns the body of `GET /api/runs/{id}/trials/{k}` (k 1-based)
    and raises `LookupError` for an unknown run or trial; `spec(run_id)` returns the run's spec as
    stored (`GET /api/runs/{id}`'s `spec`), `LookupError` for an unknown run.
    """

    def list_runs(self) -> list[dict[str, Any]]: ...

    def trial(self, run_id: int, k: int) -> dict[str, Any]: ...

    def spec(self, run_id: int) -> dict[str, Any]: ...


class ResultSource:
    """A RunSource over engine results held in memory, for scripts and tests."""

    def __init__(self, results: Mapping[int, tuple[str, RunResult]]) -> None:
        """results: run id -> (name, result)."""
        self._results = dict(results)

    def list_runs(self) -> list[dict[str, Any]]:
        """Every held result, as a finished run."""
        return [
            {"id": run_id, "name": name, "status": "done", "trials": len(result.mse)}
            for run_id, (name, result) in self._results.items()
        ]

    def trial(self, run_id: int, k: int) -> dict[str, Any]:
        """The REST trial body of trial k (1-based) of run run_id."""
        if run_id not in self._results:
            raise LookupError(f"run {run_id} not found")
        result = self._results[run_id][1]
        trials = len(result.mse)
        if not 1 <= k <= trials:
            raise LookupError(f"trial {k} of run {run_id} out of range 1..{trials}")
        axes = {}
        for name, axis in result.axes.items():
            axes[name] = {
                "r": axis.r.T.tolist(),
                "y": axis.y[k - 1].T.tolist(),
                "u": axis.u[k - 1].T.tolist(),
                "e": axis.e[k - 1].T.tolist(),
            }
        dt = next(iter(result.axes.values())).dt
        return {"trial": k, "trials": trials, "dt": dt, "axes": axes}

    def spec(self, run_id: int) -> dict[str, Any]:
        """The spec the held result was run with."""
        if run_id not in self._results:
            raise LookupError(f"run {run_id} not found")
        return self._results[run_id][1].spec


class TrialCache:
    """Parsed trials shared by every client, least recently used dropped first."""

    def __init__(self, source: RunSource, *, size: int = 64) -> None:
        self._source = source
        self._size = size
        self._items: collections.OrderedDict[tuple[int, int], TrialSignals] = collections.OrderedDict()
        self._rigs: collections.OrderedDict[int, Rigs] = collections.OrderedDict()
        self._lock = threading.Lock()

    def list_runs(self) -> list[dict[str, Any]]:
        """The source's finished runs."""
        return self._source.list_runs()

    def get(self, run_id: int, k: int) -> TrialSignals:
        """Trial k of run run_id; raises LookupError (unknown) or ValueError (malformed body)."""
        key = (run_id, k)
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                return self._items[key]
        signals = TrialSignals.from_body(self._source.trial(run_id, k))
        with self._lock:
            self._items[key] = signals
            while len(self._items) > self._size:
                self._items.popitem(last=False)
        return signals

    def rigs(self, run_id: int) -> Rigs:
        """The rig effects of run run_id (`marks.Rigs.of` its spec); LookupError if unknown.
        A stored spec this engine no longer accepts has none: its trials still show, without marks."""
        with self._lock:
            if run_id in self._rigs:
                self._rigs.move_to_end(run_id)
                return self._rigs[run_id]
        spec = self._source.spec(run_id)
        try:
            rigs = Rigs.of(spec)
        except ValueError as exc:  # pydantic's ValidationError and the engine's errors are ValueErrors
            log.warning("3D view: run %s's spec gives no rig effects (%s)", run_id, exc)
            rigs = Rigs.none()
        with self._lock:
            self._rigs[run_id] = rigs
            while len(self._rigs) > self._size:
                self._rigs.popitem(last=False)
        return rigs

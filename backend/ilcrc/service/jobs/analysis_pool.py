"""Designs (`POST /api/designs`, a run's analysis and its exported controller; `/api/designs/preview` in a pool
of its own) off the event loop: worker processes under their own concurrency limit.

A design at N = 2000 takes tens of seconds of CPU; in the service's own process it would hold the GIL
between numpy calls and slow every other request. Here it runs in a warm process of the same forkserver
as the runs (the engine is imported there already), and a request beyond `limit` designs in flight is
refused at once with 429 instead of queueing behind them.
"""

from __future__ import annotations

import asyncio
import functools
import multiprocessing as mp
import threading
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from ilcrc.engine import solutions

from ..errors import TooBusy

__all__ = ["AnalysisPool"]


def _analyse(spec: dict[str, Any]) -> dict[str, Any]:
    from ilcrc.engine import analyse

    return analyse(spec)


def _preview(spec: dict[str, Any]) -> dict[str, Any]:
    from ilcrc.engine.preview import preview

    return preview(spec)


def _controller(spec: dict[str, Any], *, fmt: str, run_id: int | None) -> dict[str, Any]:
    from ilcrc.export import controller_export, export_files

    return export_files(controller_export(spec, run_id=run_id), fmt)


class AnalysisPool:
    """At most `limit` analyses at a time, each in a worker process; `TooBusy` beyond that."""

    def __init__(self, limit: int, *, solutions_dir: Path | None = None) -> None:
        self.limit = limit
        self._in_flight = 0
        self._shared: dict[Any, asyncio.Task[dict[str, Any]]] = {}
        self._lock = threading.Lock()
        self._pool = ProcessPoolExecutor(
            max_workers=limit,
            mp_context=mp.get_context("forkserver"),
            initializer=solutions.use_directory,
            initargs=(solutions_dir,),
        )

    async def analyse(self, spec: dict[str, Any]) -> dict[str, Any]:
        """The engine's `analyse(spec)`, computed in a worker process; its exceptions are re-raised here."""
        return await self._submit(_analyse, spec)

    async def preview(self, spec: dict[str, Any]) -> dict[str, Any]:
        """The engine's launch `preview(spec)` (no lifted map; the MSE curve when cheap), likewise."""
        return await self._submit(_preview, spec)

    async def controller(self, spec: dict[str, Any], fmt: str, *, run_id: int | None) -> dict[str, bytes]:
        """The designed controller of `spec` exported in format `fmt` (`ilcrc.export`): {file name: bytes}."""
        return await self._submit(functools.partial(_controller, fmt=fmt, run_id=run_id), spec)

    async def _submit(self, work: Callable[[dict[str, Any]], dict[str, Any]], spec: dict[str, Any]) -> dict[str, Any]:
        with self._lock:
            if self._in_flight >= self.limit:
                raise TooBusy(f"{self.limit} design(s) are being computed already; try again shortly")
            self._in_flight += 1
        try:
            return await asyncio.get_running_loop().run_in_executor(self._pool, work, spec)
        finally:
            with self._lock:
                self._in_flight -= 1

    async def analyse_shared(self, key: Any, spec: dict[str, Any]) -> dict[str, Any]:
        """`analyse(spec)`, computed once for the callers that ask under the same `key` meanwhile (the
        dashboard's views of one run): they share one slot of the pool and its answer or exception."""
        loop = asyncio.get_running_loop()
        shared = self._shared.get(key)
        if shared is None or shared.get_loop() is not loop:
            shared = loop.create_task(self.analyse(spec))
            self._shared[key] = shared

            def forget(done: asyncio.Task[dict[str, Any]]) -> None:
                if self._shared.get(key) is done:
                    del self._shared[key]

            shared.add_done_callback(forget)
        return await asyncio.shield(shared)

    def shutdown(self) -> None:
        """Drop waiting work and stop the worker processes (a design in progress is abandoned)."""
        processes = list(getattr(self._pool, "_processes", {}).values())  # no public way to stop them
        self._pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.terminate()

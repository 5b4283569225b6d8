"""A small client of the ilcrc REST API (docs/api.md), used by `ilcrc submit | runs | show | sweep`.

from ilcrc.client import Client
with Client("http://127.0.0.1:8000") as api:
    run = api.submit({"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}})
    run = api.wait(run["id"])
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterable, Iterator
from types import TracebackType
from typing import Any

import httpx

__all__ = ["FINISHED", "ApiError", "Client", "parse_sse"]

FINISHED = frozenset({"done", "failed", "cancelled"})


def parse_sse(lines: Iterable[str]) -> Iterator[tuple[str, dict[str, Any]]]:
    """(event, data) pairs of a run's server-sent events, up to and including its closing event."""
    kind = "message"
    for line in lines:
        if line.startswith("event:"):
            kind = line.removeprefix("event:").strip()
        elif line.startswith("data:"):
            yield kind, json.loads(line.removeprefix("data:"))
            if kind != "progress":
                return


class ApiError(Exception):
    """A non-2xx answer: `status` and the server's `detail`."""

    def __init__(self, status: int, detail: Any) -> None:
        super().__init__(f"HTTP {status}: {detail}")
        self.status = status
        self.detail = detail


class Client:
    """Calls on one ilcrc service; every method returns the decoded JSON body.

    Every request says it is the client's (`X-Requested-With: ilcrc`, which the service asks of
    mutations) and carries `Authorization: Bearer <token>` when a token is given or `ILCRC_API_TOKEN`
    is set."""

    def __init__(self, base_url: str, *, timeout: float = 30.0, token: str | None = None) -> None:
        token = token if token is not None else os.environ.get("ILCRC_API_TOKEN", "").strip()
        headers = {"X-Requested-With": "ilcrc"} | ({"Authorization": f"Bearer {token}"} if token else {})
        self._http = httpx.Client(base_url=base_url.rstrip("/"), timeout=timeout, headers=headers)

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *exc: type[BaseException] | BaseException | TracebackType | None) -> None:
        self.close()

    def close(self) -> None:
        self._http.close()

    def _call(self, method: str, path: str, **kwargs: Any) -> Any:
        response = self._request(method, path, **kwargs)
        return None if response.status_code == 204 else response.json()

    def _request(self, method: str, path: str, **kwargs: Any) -> httpx.Response:
        """The answer; ApiError for a non-2xx one."""
        response = self._http.request(method, f"/api{path}", **kwargs)
        if response.is_error:
            try:
                detail = response.json().get("detail")
            except ValueError:
                detail = response.text
            raise ApiError(response.status_code, detail)
        return response

    def health(self) -> dict[str, Any]:
        return self._call("GET", "/health")

    def schemes(self) -> dict[str, Any]:
        """The variants, their parameters and defaults, the engine's and the server's limits."""
        return self._call("GET", "/schemes")

    def submit(self, spec: dict[str, Any], *, name: str | None = None, tags: list[str] | None = None) -> dict[str, Any]:
        """Queue a run (202); the Run."""
        body: dict[str, Any] = {"spec": spec, "tags": tags or []}
        if name is not None:
            body["name"] = name
        return self._call("POST", "/runs", json=body)

    def runs(self, **filters: Any) -> dict[str, Any]:
        """`{"data": [Run], "count": n}`; filters: status, mode, models, error_path, tag, sort, limit, offset."""
        return self._call("GET", "/runs", params={k: v for k, v in filters.items() if v is not None})

    def run(self, run_id: int) -> dict[str, Any]:
        return self._call("GET", f"/runs/{run_id}")

    def metrics(self, run_id: int) -> dict[str, Any]:
        return self._call("GET", f"/runs/{run_id}/metrics")

    def trial(self, run_id: int, k: int) -> dict[str, Any]:
        """Signals of trial k (1-based)."""
        return self._call("GET", f"/runs/{run_id}/trials/{k}")

    def controller(self, run_id: int, fmt: str) -> bytes:
        """The run's designed controller exported as `fmt` (json | mat | c: a zip of the header and source)."""
        return self._request("GET", f"/runs/{run_id}/controller", params={"format": fmt}).content

    def open_measured(self, run_id: int, *, trials: int, source: dict[str, Any], name: str | None = None) -> Any:
        """A running measured run of run `run_id`'s design, streamed by this client (201)."""
        body: dict[str, Any] = {"trials": trials, "source": source} | ({"name": name} if name else {})
        return self._call("POST", f"/runs/{run_id}/measured", json=body)

    def put_measured_trial(self, run_id: int, k: int, body: dict[str, Any]) -> dict[str, Any]:
        """Trial k of a streamed measured run (`body` as PUT /api/runs/{id}/measured/trials/{k} takes it)."""
        return self._call("PUT", f"/runs/{run_id}/measured/trials/{k}", json=body)

    def finish_measured(self, run_id: int, *, ended: str) -> dict[str, Any]:
        """End a streamed measured run (done with its trials); the Run."""
        return self._call("POST", f"/runs/{run_id}/measured/finish", json={"ended": ended})

    def import_measurements(
        self, run_id: int, data: bytes, *, name: str | None = None, tags: list[str] | None = None
    ) -> dict[str, Any]:
        """A file of measured trials (CSV, NPZ or MAT bytes) as a measured run of run `run_id`'s design (201)."""
        params: dict[str, Any] = {"tags": tags or []} | ({"name": name} if name else {})
        headers = {"Content-Type": "application/octet-stream"}
        return self._call("POST", f"/runs/{run_id}/measurements", content=data, params=params, headers=headers)

    def cancel(self, run_id: int) -> dict[str, Any]:
        return self._call("POST", f"/runs/{run_id}/cancel")

    def delete(self, run_id: int) -> None:
        self._call("DELETE", f"/runs/{run_id}")

    def events(self, run_id: int) -> Iterator[tuple[str, dict[str, Any]]]:
        """(event, data) pairs of the run's SSE stream, until its closing event (or until the service stops,
        which ends the stream without one)."""
        with self._http.stream("GET", f"/api/runs/{run_id}/events", timeout=None) as response:
            if response.is_error:
                response.read()
                raise ApiError(response.status_code, response.json().get("detail"))
            yield from parse_sse(response.iter_lines())

    def wait(self, run_id: int) -> dict[str, Any]:
        """Follow the run's events to its end; the Run then (still queued if the service stopped first: a run
        it interrupts is queued again)."""
        for _kind, _data in self.events(run_id):
            pass
        return self.run(run_id)

    def submit_sweep(self, body: dict[str, Any]) -> dict[str, Any]:
        """Start a sweep (202): `body` as POST /api/sweeps takes it (spec, grid, sampling, conditions, ...)."""
        return self._call("POST", "/sweeps", json=body)

    def sweep(self, sweep_id: int) -> dict[str, Any]:
        """The sweep with every point and the best one."""
        return self._call("GET", f"/sweeps/{sweep_id}")

    def sweeps(self, *, limit: int = 50, offset: int = 0) -> dict[str, Any]:
        return self._call("GET", "/sweeps", params={"limit": limit, "offset": offset})

    def cancel_sweep(self, sweep_id: int) -> dict[str, Any]:
        return self._call("POST", f"/sweeps/{sweep_id}/cancel")

    def delete_sweep(self, sweep_id: int, *, keep_runs: bool = False) -> None:
        self._call("DELETE", f"/sweeps/{sweep_id}", params={"keep_runs": keep_runs})

    def wait_sweep(self, sweep_id: int, *, poll_s: float = 0.5, on_progress: Any = None) -> dict[str, Any]:
        """Poll the sweep until it is no longer running (`on_progress(done, total)` on each change); the
        finished sweep."""
        seen = None
        while True:
            sweep = self.sweep(sweep_id)
            progress = (sweep["progress"]["done"], sweep["progress"]["total"])
            if on_progress is not None and progress != seen:
                on_progress(*progress)
                seen = progress
            if sweep["status"] != "running":
                return sweep
            time.sleep(poll_s)

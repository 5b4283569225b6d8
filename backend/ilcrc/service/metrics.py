"""`GET /metrics`: the service's metrics in Prometheus' text format, through `prometheus-client`.

- `ilcrc_http_requests_total{method, route, status}` and `ilcrc_http_request_duration_seconds{method, route}`
  (a histogram): every answered request (`observe.RequestRecord`), by route template, so that
  `/api/runs/7` and `/api/runs/8` are one series;
- `ilcrc_runs{status}`: the stored runs by status; `ilcrc_queue_length`: the runs waiting for a worker;
  `ilcrc_workers_busy` and `ilcrc_workers`: runs being computed, and the runs the service computes at a time
  (these four are read from the store at each scrape; a database that cannot answer leaves them out);
- `ilcrc_database_errors_total{error}`: every error the database driver raised to the service, by its class
  (`OperationalError` for a locked or unreachable database), counted by SQLAlchemy's `handle_error` event.

Each app has its own registry (never the library's global one), so two apps in one process do not mix.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable

from fastapi import APIRouter, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import Response
from prometheus_client import CollectorRegistry, Counter, Histogram
from prometheus_client.exposition import choose_encoder
from prometheus_client.metrics_core import GaugeMetricFamily, Metric
from sqlalchemy import Engine, event
from sqlalchemy.engine import ExceptionContext
from sqlalchemy.exc import SQLAlchemyError

from .models import RunStatus
from .observe import RequestRecord
from .store_errors import reason_of

__all__ = ["ServiceMetrics", "router"]

log = logging.getLogger(__name__)

LATENCY_BUCKETS = (0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0, 60.0)
"""Seconds: from a cached read (a millisecond) to an event stream that followed a run (minutes: +Inf)."""

router = APIRouter(tags=["meta"])


class ServiceMetrics:
    """The registry and the service's metrics; see the module docstring. `runs_by_status` is called at each
    scrape (from a worker thread); until `watch_store` gives it, the store's metrics are left out."""

    def __init__(self, *, workers: int) -> None:
        self.registry = CollectorRegistry(auto_describe=True)
        self.requests = Counter(
            "ilcrc_http_requests",
            "HTTP requests answered, by method, route template and status.",
            ["method", "route", "status"],
            registry=self.registry,
        )
        self.latency = Histogram(
            "ilcrc_http_request_duration_seconds",
            "Time from a request's arrival to the end of its answer, by method and route template.",
            ["method", "route"],
            buckets=LATENCY_BUCKETS,
            registry=self.registry,
        )
        self.database_errors = Counter(
            "ilcrc_database_errors",
            "Errors the database driver raised to the service, by their class.",
            ["error"],
            registry=self.registry,
        )
        self._store = _StoreCollector(workers)
        self.registry.register(self._store)

    def observe(self, record: RequestRecord) -> None:
        """Count an answered request (an observer of `observe.RequestObserver`)."""
        self.requests.labels(record.method, record.route, str(record.status)).inc()
        self.latency.labels(record.method, record.route).observe(record.duration_s)

    def watch_store(self, engine: Engine, runs_by_status: Callable[[], dict[str, int]]) -> None:
        """Count `engine`'s database errors, and read the runs by status from `runs_by_status` at each scrape."""
        event.listen(engine, "handle_error", self._database_error)
        self._store.runs_by_status = runs_by_status

    def _database_error(self, context: ExceptionContext) -> None:
        self.database_errors.labels(type(context.sqlalchemy_exception or context.original_exception).__name__).inc()

    def exposition(self, accept: str) -> tuple[bytes, str]:
        """The metrics in the format `accept` asks for (Prometheus text by default), and its content type."""
        encode, content_type = choose_encoder(accept)
        return encode(self.registry), content_type


class _StoreCollector:
    """The run metrics, read from the store when scraped."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self.runs_by_status: Callable[[], dict[str, int]] | None = None

    def describe(self) -> Iterable[Metric]:
        return []  # read at scrape time only: never while the registry is built

    def collect(self) -> Iterable[Metric]:
        if self.runs_by_status is None:
            return
        try:
            counts = self.runs_by_status()
        except SQLAlchemyError as exc:  # counted by the handle_error event; the other metrics still go out
            log.warning("metrics: the runs could not be counted: %s", reason_of(exc))
            return
        runs = GaugeMetricFamily("ilcrc_runs", "Stored runs by status.", labels=["status"])
        for status in RunStatus:
            runs.add_metric([status.value], counts.get(status.value, 0))
        yield runs
        yield GaugeMetricFamily(
            "ilcrc_queue_length", "Runs waiting for a worker.", value=counts.get(RunStatus.queued.value, 0)
        )
        yield GaugeMetricFamily(
            "ilcrc_workers_busy", "Runs being computed (one worker each).", value=counts.get(RunStatus.running, 0)
        )
        yield GaugeMetricFamily("ilcrc_workers", "Runs the service computes at a time.", value=self.workers)


@router.get("/metrics", include_in_schema=False)
async def metrics(request: Request) -> Response:
    """The service's metrics (module docstring); the store is read in a worker thread."""
    service: ServiceMetrics = request.app.state.metrics
    body, content_type = await run_in_threadpool(service.exposition, request.headers.get("accept", ""))
    return Response(body, media_type=content_type)

"""The service's log: one record per line on standard error, at `log_level`, as text or as JSON
(`log_format`), each with its time (UTC, milliseconds), level, logger, the request id of the request being
served (`observe.REQUEST_ID`, `-` outside one) and the message; a request's own line (`log_request`, logger
`ilcrc.requests`) adds its method, path, status and duration.

    2025-05-01T09:30:12.345Z INFO ilcrc.requests [3f2a9c1d0b7e4a55] POST /api/runs 202 12.3 ms
    {"time": "2025-05-01T09:30:12.345Z", "level": "INFO", "logger": "ilcrc.requests", "request_id": "3f2a...",
     "message": "POST /api/runs 202 12.3 ms", "method": "POST", "path": "/api/runs", "status": 202,
     "duration_ms": 12.3}

uvicorn's own records go through the same handler; its access log is off (`log_request` replaces it), and
so are Alembic's two set-up lines before each migration (`Context impl ...`, `Will assume ...`).
Requests that a probe or a scraper repeats (`QUIET_PATHS`) are logged at DEBUG, the rest at INFO, and a
5xx answer at WARNING (its cause is logged where it happened).
"""

from __future__ import annotations

import json
import logging
import sys
import time
from typing import Any

from .observe import REQUEST_ID, RequestRecord

__all__ = ["QUIET_PATHS", "JsonFormatter", "TextFormatter", "configure", "log_request"]

QUIET_PATHS = ("/api/health", "/api/ready", "/metrics")
_REQUEST_FIELDS = ("method", "path", "status", "duration_ms")
requests = logging.getLogger("ilcrc.requests")


def _timestamp(record: logging.LogRecord) -> str:
    seconds = time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(record.created))
    return f"{seconds}.{int(record.msecs):03d}Z"


class _RequestId(logging.Filter):
    """Stamps each record with the id of the request being served."""

    def filter(self, record: logging.LogRecord) -> bool:
        record.request_id = REQUEST_ID.get() or "-"
        return True


class _AlembicSetUp(logging.Filter):
    """Drops the two lines Alembic logs whenever it looks at a database; its steps stay."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not str(record.msg).startswith(("Context impl", "Will assume"))


class TextFormatter(logging.Formatter):
    """`TIME LEVEL LOGGER [REQUEST_ID] MESSAGE`, then the traceback if any."""

    def format(self, record: logging.LogRecord) -> str:
        request_id = getattr(record, "request_id", "-")
        line = f"{_timestamp(record)} {record.levelname} {record.name} [{request_id}] {record.getMessage()}"
        if record.exc_info:
            line += "\n" + self.formatException(record.exc_info)
        return line


class JsonFormatter(logging.Formatter):
    """One JSON object per record: time, level, logger, request_id, message, a request's fields, and the
    traceback as `exception`."""

    def format(self, record: logging.LogRecord) -> str:
        out: dict[str, Any] = {
            "time": _timestamp(record),
            "level": record.levelname,
            "logger": record.name,
            "request_id": getattr(record, "request_id", "-"),
            "message": record.getMessage(),
        }
        out |= {name: getattr(record, name) for name in _REQUEST_FIELDS if hasattr(record, name)}
        if record.exc_info:
            out["exception"] = self.formatException(record.exc_info)
        return json.dumps(out, default=str)


def configure(*, level: str, fmt: str) -> None:
    """Send every record of `level` and above to standard error in `fmt` (`text` | `json`), uvicorn's
    included; replaces any handler configured before (a second call reconfigures)."""
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(JsonFormatter() if fmt == "json" else TextFormatter())
    handler.addFilter(_RequestId())
    root = logging.getLogger()
    for handler_before in root.handlers[:]:
        root.removeHandler(handler_before)
    root.addHandler(handler)
    root.setLevel(level)
    for name in ("uvicorn", "uvicorn.error"):
        logging.getLogger(name).handlers.clear()
        logging.getLogger(name).propagate = True
    logging.getLogger("uvicorn.access").disabled = True
    migration = logging.getLogger("alembic.runtime.migration")
    for filter_before in migration.filters[:]:
        migration.removeFilter(filter_before)
    migration.addFilter(_AlembicSetUp())


def log_request(record: RequestRecord) -> None:
    """The request's line (an observer of `observe.RequestObserver`)."""
    if record.status >= 500:
        level = logging.WARNING
    elif record.path.endswith(QUIET_PATHS):
        level = logging.DEBUG
    else:
        level = logging.INFO
    duration_ms = round(record.duration_s * 1000, 1)
    fields = {"method": record.method, "path": record.path, "status": record.status, "duration_ms": duration_ms}
    requests.log(level, "%s %s %d %.1f ms", record.method, record.path, record.status, duration_ms, extra=fields)

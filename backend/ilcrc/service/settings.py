"""The service's settings, in one object read once at start: the environment (`ILCRC_*`), then the
command line's flags, which override it (`ilcrc serve --print-config` shows the result).

Every field is one setting, `ILCRC_<FIELD>`, and its docstring is what it means: docs/settings.md is the
table of them all, generated from this class (`python -m ilcrc.service.settings_table`), and a test keeps
the two equal.
"""

from __future__ import annotations

import math
import os
import re
import sys
import urllib.parse
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import AliasChoices, Field, SecretStr, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

from ..origins import Origin
from .db import BUSY_TIMEOUT_MS

__all__ = [
    "Settings",
    "default_database_url",
    "origin_of",
    "shipped",
    "shipped_dashboard",
    "shipped_migrations",
    "usable_cpus",
    "user_data_dir",
]

_PACKAGE = Path(__file__).resolve().parents[1]  # ilcrc/


def shipped(name: str) -> Path:
    """The directory `name` (`web`, `alembic`) that a wheel carries inside the package, or in a checkout
    the repository's top-level one (pyproject.toml's force-include maps the second onto the first)."""
    inside = _PACKAGE / name
    return inside if inside.is_dir() else _PACKAGE.parents[1] / name


def origin_of(url: str) -> str:
    """`scheme://host[:port]` of an absolute URL (`https://lab.example/ilcrc/view/` -> `https://lab.example`)."""
    parts = urllib.parse.urlsplit(url.strip())
    return f"{parts.scheme}://{parts.netloc}"


def user_data_dir() -> Path:
    """Where ilcrc keeps its database: XDG data home on Linux, the platform's usual place elsewhere."""
    if sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA", Path.home() / "AppData" / "Local"))
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Application Support"
    else:
        base = Path(os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share")
    return base / "ilcrc"


def default_database_url() -> str:
    """A SQLite file `ilcrc.db` in the user's data directory (`$XDG_DATA_HOME/ilcrc/`, else
    `~/.local/share/ilcrc/`; on macOS `~/Library/Application Support/ilcrc/`, on Windows `%LOCALAPPDATA%\\ilcrc\\`)."""
    return f"sqlite:///{user_data_dir() / 'ilcrc.db'}"


def usable_cpus(cgroup: Path = Path("/sys/fs/cgroup")) -> int:
    """The CPUs this process may use: its affinity, capped by a cgroup CPU quota (a container's limit),
    which `os.cpu_count()` ignores."""
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    quota = _cgroup_quota(cgroup)
    return max(1, min(cpus, math.ceil(quota))) if quota else max(1, cpus)


def _cgroup_quota(cgroup: Path) -> float | None:
    """CPUs allowed by the cgroup v2 `cpu.max` or v1 `cpu.cfs_quota_us`, None when unlimited or unknown."""
    try:
        if (cgroup / "cpu.max").exists():
            quota, period = (cgroup / "cpu.max").read_text().split()[:2]
        else:
            quota = (cgroup / "cpu" / "cpu.cfs_quota_us").read_text().strip()
            period = (cgroup / "cpu" / "cpu.cfs_period_us").read_text().strip()
    except (OSError, ValueError):
        return None
    if quota in ("max", "-1") or float(period) <= 0:
        return None
    return float(quota) / float(period)


def shipped_dashboard() -> Path:
    """The dashboard the package carries (`ilcrc/web`; in a checkout the top-level `web/`)."""
    return shipped("web")


def shipped_migrations() -> Path:
    """The migrations the package carries (`ilcrc/alembic`; in a checkout the top-level `alembic/`)."""
    return shipped("alembic")


_LEVELS = ("DEBUG", "INFO", "WARNING", "ERROR")
Names = Annotated[tuple[str, ...], NoDecode]  # from the environment as a comma-separated list
ROOT_PATH = re.compile(r"(/[A-Za-z0-9._~-]+)*")


class Settings(BaseSettings):
    """Everything the app factory needs; invalid values fail at start with the field's name."""

    model_config = SettingsConfigDict(
        env_prefix="ILCRC_", extra="forbid", frozen=True, validate_by_name=True, use_attribute_docstrings=True
    )

    database_url: str = Field(default_factory=default_database_url)
    """Where runs are stored: any SQLAlchemy URL (`sqlite:////data/ilcrc.db`,
    `postgresql+psycopg://user:password@host/db`); `ilcrc serve --db PATH` gives a SQLite file instead."""
    database_wait_s: Annotated[float, Field(ge=0)] = 30.0
    """How long `ilcrc serve` waits at start for a database that refuses connections (a PostgreSQL server
    still starting) before it gives up with exit status 2."""
    workers: Annotated[int, Field(ge=1, le=64)] = Field(default_factory=usable_cpus)
    """Runs computed at a time (`ilcrc serve --workers`), each in its own worker process."""
    host: str = "127.0.0.1"
    """The address the API, the dashboard and the 3D view listen on (`--host`); off loopback it needs
    `api_token`."""
    port: Annotated[int, Field(ge=0, le=65535)] = 8000
    """The API's and the dashboard's port (`--port`)."""
    root_path: str = ""
    """The path the service is served under behind a proxy (`/ilcrc`): the dashboard, the API and the OpenAPI
    page answer at `/ilcrc/...` as well as at `/...`; empty: at the root."""
    viewer_port: Annotated[int, Field(ge=0, le=65535)] | None = 8080
    """The 3D view's port (`--viewer-port`; 0: a free one, which `/api/health` names)."""
    viewer_url: str | None = None
    """Where browsers reach the 3D view when it is not the dashboard's host on `viewer_port` (a proxy:
    `https://lab.example/ilcrc/view/`); its origin may open the view's websocket."""
    web_dir: Path = Field(default_factory=shipped_dashboard)
    """The dashboard's files."""
    migrations_dir: Path = Field(default_factory=shipped_migrations)
    """The database migrations (Alembic's script directory)."""
    log_level: Literal["DEBUG", "INFO", "WARNING", "ERROR"] = "INFO"
    """The least severe log records written (to standard error)."""
    log_format: Literal["text", "json"] = "text"
    """`text`: one line per record (time, level, logger, request id, message); `json`: one JSON object per
    line with the same fields, for a log collector."""
    max_request_bytes: Annotated[int, Field(ge=1024)] = 1_048_576
    """The largest request body accepted (413 beyond)."""
    max_upload_bytes: Annotated[int, Field(ge=1024)] = 64 * 1_048_576
    """The largest file of measured trials (`POST /api/runs/{id}/measurements`): 50 trials of three axes at N = 2000
    as CSV are about 25 MB."""
    max_active_runs: Annotated[int, Field(ge=1)] = 100
    """Runs queued or running at once (429 beyond)."""
    max_page_size: Annotated[int, Field(ge=1)] = 500
    """The most runs one page of `GET /api/runs` returns."""
    cancel_grace_s: Annotated[float, Field(gt=0)] = 2.0
    """How long a cancelled run may take to stop at its next trial before its worker is terminated."""
    worker_nice: Annotated[int, Field(ge=0, le=19)] = 10
    """How much lower the run workers' CPU priority is than the service's (Unix nice): with every CPU busy
    computing runs, the API still answers at once; runs take the CPU the API leaves."""
    design_concurrency: Annotated[int, Field(ge=1, le=64)] = 1
    """Design analyses (`/api/designs`, a run's analysis) computed at a time (429 beyond)."""
    preview_concurrency: Annotated[int, Field(ge=1, le=64)] = 1
    """Launch previews computed at a time (`POST /api/designs/preview`, 429 beyond), apart from the designs."""
    shutdown_grace_s: Annotated[float, Field(gt=0)] = 3.0
    """How long open requests get to finish when the service stops (event streams are closed at once)."""
    read_cache_bytes: Annotated[int, Field(ge=0)] = 64 * 1024 * 1024
    """Memory for the encoded metrics and trials of finished runs (`finished_reads`); 0 turns it off."""
    store_patience_s: Annotated[float, Field(gt=0)] = 120.0
    """How long a finished run's result is offered again to a database that errs (locked, stopped, disk full),
    from the run's end, before the run fails with the reason (service/runner.py)."""
    busy_timeout_ms: Annotated[int, Field(ge=1, le=3_600_000)] = BUSY_TIMEOUT_MS
    """How long one SQLite write waits for a file another writer holds before it counts as busy (a request's
    503; a result's write is tried again, up to `store_patience_s`). The service's own writers queue in the
    process first, each for up to this long, so only another program's writer (the CLI, a backup) is met at
    SQLite's lock."""
    measured_lease_s: Annotated[float, Field(gt=0)] = 60.0
    """A measured run streamed by a bridge (`ilcrc rig bridge`) that stores no trial for this long is closed, done
    with the trials it has (a bridge killed without closing it)."""
    solutions_dir: Path | None = Field(
        default=None, validation_alias=AliasChoices("solutions_dir", "ILCRC_SOLUTIONS_DIR", "ILCRC_SOLUTIONS")
    )
    """Where runs share remembered Riccati solutions (a cache, safe to delete); unset: `solutions/` beside
    the SQLite file, else in the user data directory."""
    allowed_hosts: Names = ()
    """Host names accepted besides the loopback names and the bound address, comma-separated
    (service/security.py)."""
    allowed_origins: Names = ()
    """Origins (`https://lab.example:8443`) accepted besides the request's own, also by the 3D view,
    comma-separated."""
    api_token: SecretStr | None = None
    """When set, every mutating request needs `Authorization: Bearer <token>`; required off loopback."""
    dask_scheduler: Annotated[str, Field(pattern=r"^(tcp|tls)://[^\s/]+:\d{1,5}$")] | None = None
    """A Dask scheduler (`tcp://HOST:8786`): runs execute on its workers instead of the local pool
    (`jobs/dask_executor.py`; needs the `dask` extra)."""

    @field_validator("allowed_hosts", "allowed_origins", mode="before")
    @classmethod
    def _split(cls, value: Any) -> Any:
        if isinstance(value, str):
            return tuple(item.strip() for item in value.split(",") if item.strip())
        return value

    @field_validator("api_token", "viewer_url", "dask_scheduler", mode="before")
    @classmethod
    def _empty_is_none(cls, value: Any) -> Any:
        return None if isinstance(value, str) and not value.strip() else value

    @field_validator("log_level", "log_format", mode="before")
    @classmethod
    def _case(cls, value: Any) -> Any:
        if not isinstance(value, str):
            return value
        return value.strip().upper() if value.strip().upper() in _LEVELS else value.strip().lower()

    @field_validator("root_path")
    @classmethod
    def _root_path(cls, value: str) -> str:
        path = value.strip().rstrip("/")
        if not ROOT_PATH.fullmatch(path):
            raise ValueError(f"{value!r} is not a path like /ilcrc (letters, digits, . _ ~ - between slashes)")
        return path

    @field_validator("viewer_url")
    @classmethod
    def _viewer_url(cls, value: str | None) -> str | None:
        if value is not None and Origin.parse(origin_of(value)) is None:
            raise ValueError(f"{value!r} is not an absolute http:// or https:// URL")
        return value

    def viewer_origin(self) -> str | None:
        """The origin of `viewer_url` (the page that opens the view's websocket), None when it is unset."""
        return None if self.viewer_url is None else origin_of(self.viewer_url)

    def solution_store(self) -> Path:
        """Where runs share Riccati solutions (`engine.solutions`): `solutions_dir`, else `solutions/`
        next to the SQLite file, else in `user_data_dir()`."""
        if self.solutions_dir is not None:
            return self.solutions_dir
        prefix = "sqlite:///"
        if self.database_url.startswith(prefix) and self.database_url != prefix + ":memory:":
            return Path(self.database_url[len(prefix) :]).parent / "solutions"
        return user_data_dir() / "solutions"

    @classmethod
    def for_sqlite_file(cls, path: Path, **values: Any) -> Settings:
        """Settings for a database file given as a path (`ilcrc serve --db PATH`)."""
        return cls(database_url=f"sqlite:///{Path(path).expanduser().resolve()}", **values)

    def shown(self) -> dict[str, Any]:
        """The settings as `--print-config` prints them: JSON values, the token masked."""
        out = self.model_dump(mode="json")
        out["api_token"] = "********" if self.api_token is not None else None
        return out

    def server_limits(self) -> dict[str, int]:
        """The limits the service adds to the engine's (returned by `/api/schemes`)."""
        return {
            "max_request_bytes": self.max_request_bytes,
            "max_upload_bytes": self.max_upload_bytes,
            "max_active_runs": self.max_active_runs,
            "max_page_size": self.max_page_size,
            "workers": self.workers,
            "design_concurrency": self.design_concurrency,
            "preview_concurrency": self.preview_concurrency,
        }

"""The service's settings, in one object read once at start: the environment (`ILCRC_*`), then the
command line's flags, which override it (`ilcrc serve --print-config` shows the result).

| setting | environment | default |
|---|---|---|
| database_url | ILCRC_DATABASE_URL | a SQLite file `ilcrc.db` in `user_data_dir()` |
| host, port | ILCRC_HOST, ILCRC_PORT | 127.0.0.1, 8000 |
| viewer_port | ILCRC_VIEWER_PORT | 8080 (0: a free port) |
| viewer_url | ILCRC_VIEWER_URL | none: the dashboard uses its own host and `viewer_port` |
| workers | ILCRC_WORKERS | the CPUs this process may use (affinity and cgroup quota) |
| api_token | ILCRC_API_TOKEN | none (required off loopback) |
| allowed_hosts, allowed_origins | ILCRC_ALLOWED_HOSTS, ILCRC_ALLOWED_ORIGINS | none (comma-separated) |
| solutions_dir | ILCRC_SOLUTIONS_DIR (or ILCRC_SOLUTIONS) | `solutions/` beside the SQLite file |
| dask_scheduler | ILCRC_DASK_SCHEDULER | none: runs go to the local process pool of `workers` |

and the limits below, each `ILCRC_<NAME>`.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path
from typing import Annotated, Any

from pydantic import AliasChoices, Field, SecretStr, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

__all__ = ["Settings", "default_database_url", "shipped", "usable_cpus", "user_data_dir"]

_PACKAGE = Path(__file__).resolve().parents[1]  # ilcrc/


def shipped(name: str) -> Path:
    """The directory `name` (`web`, `alembic`) that a wheel carries inside the package, or in a checkout
    the repository's top-level one (pyproject.toml's force-include maps the second onto the first)."""
    inside = _PACKAGE / name
    return inside if inside.is_dir() else _PACKAGE.parents[1] / name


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
    """A SQLite file `ilcrc.db` in `user_data_dir()` (ILCRC_DATABASE_URL overrides it)."""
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


Names = Annotated[tuple[str, ...], NoDecode]  # from the environment as a comma-separated list


class Settings(BaseSettings):
    """Everything the app factory needs; invalid values fail at start with the field's name."""

    model_config = SettingsConfigDict(env_prefix="ILCRC_", extra="forbid", frozen=True, validate_by_name=True)

    database_url: str = Field(default_factory=default_database_url)
    workers: Annotated[int, Field(ge=1, le=64)] = Field(default_factory=usable_cpus)
    host: str = "127.0.0.1"
    port: Annotated[int, Field(ge=0, le=65535)] = 8000
    viewer_port: Annotated[int, Field(ge=0, le=65535)] | None = 8080
    viewer_url: str | None = None
    """Where browsers reach the 3D view when it is not the dashboard's host and `viewer_port` (a proxy)."""
    web_dir: Path = Field(default_factory=lambda: shipped("web"))
    migrations_dir: Path = Field(default_factory=lambda: shipped("alembic"))
    max_request_bytes: Annotated[int, Field(ge=1024)] = 1_048_576
    max_upload_bytes: Annotated[int, Field(ge=1024)] = 64 * 1_048_576
    """The largest file of measured trials (`POST /api/runs/{id}/measurements`): 50 trials of three axes at N = 2000
    as CSV are about 25 MB."""
    max_active_runs: Annotated[int, Field(ge=1)] = 100
    max_page_size: Annotated[int, Field(ge=1)] = 500
    cancel_grace_s: Annotated[float, Field(gt=0)] = 2.0
    worker_nice: Annotated[int, Field(ge=0, le=19)] = 10
    """How much lower the run workers' CPU priority is than the service's (Unix nice): with every CPU busy
    computing runs, the API still answers at once; runs take the CPU the API leaves."""
    design_concurrency: Annotated[int, Field(ge=1, le=64)] = 1
    preview_concurrency: Annotated[int, Field(ge=1, le=64)] = 1
    """Launch previews computed at a time (`POST /api/designs/preview`, 429 beyond), apart from the designs."""
    shutdown_grace_s: Annotated[float, Field(gt=0)] = 3.0
    """Open requests (event streams) get this long when the service stops."""
    read_cache_bytes: Annotated[int, Field(ge=0)] = 64 * 1024 * 1024
    """Memory for the encoded metrics and trials of finished runs (`finished_reads`); 0 turns it off."""
    store_patience_s: Annotated[float, Field(gt=0)] = 120.0
    """How long a finished run's result waits for a locked database before the run fails with the reason."""
    measured_lease_s: Annotated[float, Field(gt=0)] = 60.0
    """A measured run streamed by a bridge (`ilcrc rig bridge`) that stores no trial for this long is closed, done
    with the trials it has (a bridge killed without closing it)."""
    solutions_dir: Path | None = Field(
        default=None, validation_alias=AliasChoices("solutions_dir", "ILCRC_SOLUTIONS_DIR", "ILCRC_SOLUTIONS")
    )
    allowed_hosts: Names = ()
    """Host names accepted besides the loopback names and the bound address (service/security.py)."""
    allowed_origins: Names = ()
    """Origins (`https://lab.example:8443`) accepted besides the request's own, also by the 3D view."""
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

"""The service's settings, validated once at start (from the environment, then the command line)."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, SecretStr

__all__ = ["Settings", "default_database_url", "user_data_dir"]

_REPO_ROOT = Path(__file__).resolve().parents[3]


def user_data_dir() -> Path:
    """Where ilcrc keeps its database: XDG data home on Linux, the platform's usual place elsewhere."""
    if sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA", Path.home() / "AppData" / "Local"))
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Application Support"
    else:
        base = Path(os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share")
    return base / "ilcrc"


def _env_list(name: str) -> tuple[str, ...]:
    """A comma-separated environment variable as a tuple of its non-empty, stripped items."""
    return tuple(item.strip() for item in os.environ.get(name, "").split(",") if item.strip())


def _env_secret(name: str) -> SecretStr | None:
    value = os.environ.get(name, "").strip()
    return SecretStr(value) if value else None


def default_database_url() -> str:
    """`ILCRC_DATABASE_URL` if set, else a SQLite file `ilcrc.db` in `user_data_dir()`."""
    return os.environ.get("ILCRC_DATABASE_URL") or f"sqlite:///{user_data_dir() / 'ilcrc.db'}"


class Settings(BaseModel):
    """Everything the app factory needs; invalid values fail at start with the field's name."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    database_url: str = Field(default_factory=default_database_url)
    workers: Annotated[int, Field(ge=1, le=64)] = Field(default_factory=lambda: os.cpu_count() or 1)
    host: str = "127.0.0.1"
    port: Annotated[int, Field(ge=0, le=65535)] = 8000
    viewer_port: Annotated[int, Field(ge=0, le=65535)] | None = 8080
    web_dir: Path = _REPO_ROOT / "web"
    migrations_dir: Path = _REPO_ROOT / "alembic"
    max_request_bytes: Annotated[int, Field(ge=1024)] = 1_048_576
    max_active_runs: Annotated[int, Field(ge=1)] = 100
    max_page_size: Annotated[int, Field(ge=1)] = 500
    cancel_grace_s: Annotated[float, Field(gt=0)] = 2.0
    design_concurrency: Annotated[int, Field(ge=1, le=64)] = 1
    shutdown_grace_s: Annotated[float, Field(gt=0)] = 3.0  # open requests (event streams) get this long at a stop
    store_patience_s: Annotated[float, Field(gt=0)] = 120.0  # how long a finished run's result waits for a locked database
    solutions_dir: Path | None = Field(default_factory=lambda: Path(os.environ["ILCRC_SOLUTIONS"])
                                       if os.environ.get("ILCRC_SOLUTIONS") else None)
    allowed_hosts: tuple[str, ...] = Field(default_factory=lambda: _env_list("ILCRC_ALLOWED_HOSTS"))
    """Host names accepted besides the loopback names and the bound address (service/security.py)."""
    allowed_origins: tuple[str, ...] = Field(default_factory=lambda: _env_list("ILCRC_ALLOWED_ORIGINS"))
    """Origins (`https://lab.example:8443`) accepted besides the request's own, also by the 3D view."""
    api_token: SecretStr | None = Field(default_factory=lambda: _env_secret("ILCRC_API_TOKEN"))
    """When set, every mutating request needs `Authorization: Bearer <token>`; required off loopback."""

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

    def server_limits(self) -> dict[str, int]:
        """The limits the service adds to the engine's (returned by `/api/schemes`)."""
        return {
            "max_request_bytes": self.max_request_bytes,
            "max_active_runs": self.max_active_runs,
            "max_page_size": self.max_page_size,
            "workers": self.workers,
            "design_concurrency": self.design_concurrency,
        }

"""The service's own errors; `failures` answers them with their HTTP statuses (404, 409, 429, 503)."""

from __future__ import annotations

from typing import ClassVar

__all__ = ["Conflict", "NotFound", "ServiceError", "TooBusy", "Unavailable"]


class ServiceError(Exception):
    """Base: `message` is what the client is told, `headers` go with the response."""

    status_code = 400
    headers: ClassVar[dict[str, str]] = {}

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


class NotFound(ServiceError, LookupError):
    status_code = 404


class Conflict(ServiceError):
    status_code = 409


class TooBusy(ServiceError):
    """A limit is reached; the client may retry later."""

    status_code = 429
    headers: ClassVar[dict[str, str]] = {"Retry-After": "1"}


class Unavailable(ServiceError):
    """The database is busy or does not answer for now; the client may retry."""

    status_code = 503
    headers: ClassVar[dict[str, str]] = {"Retry-After": "1"}

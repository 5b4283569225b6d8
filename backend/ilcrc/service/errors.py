"""The service's own errors; `app` maps them to HTTP statuses (404, 409, 429)."""

from __future__ import annotations

__all__ = ["ServiceError", "NotFound", "Conflict", "TooBusy"]


class ServiceError(Exception):
    """Base: `message` is what the client is told."""

    status_code = 400

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


class NotFound(ServiceError, LookupError):
    status_code = 404


class Conflict(ServiceError):
    status_code = 409


class TooBusy(ServiceError):
    status_code = 429

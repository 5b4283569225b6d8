"""The engine's errors: each names what was wrong so that a CLI or an HTTP 422 can show it."""

from __future__ import annotations

__all__ = ["Cancelled", "DesignError", "EngineError", "SimulationError", "SpecError"]


class EngineError(ValueError):
    """Base class: `field` is the spec path the message is about (may be empty)."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}" if field else message)
        self.field = field
        self.message = message

    def __reduce__(self) -> tuple[type[EngineError], tuple[str, str]]:
        """Pickled by field and message, so that it crosses a process boundary unchanged."""
        return (type(self), (self.field, self.message))


class SpecError(EngineError):
    """The spec is well-formed but inconsistent (lengths, shapes, limits)."""


class DesignError(EngineError):
    """The design cannot be done (not stabilisable/detectable, wrong weight size, p < m)."""


class SimulationError(EngineError):
    """The simulation left the range of finite numbers."""


class Cancelled(Exception):
    """A run was stopped by its caller."""

"""What a design is for: a scheme, the three choices of the paper's comparison (docs/design.md, section 1.7).

A leaf of the engine: `controller.Design`, the structures and the stepper name a scheme by this protocol, and
the spec's validated `spec.Scheme` (checked against the registered structures) is one. So the structures,
which the spec validates against, need not import the spec.
"""

from __future__ import annotations

from typing import Protocol

__all__ = ["Scheme"]


class Scheme(Protocol):
    """`mode` "ilc" | "rc", `models` 1 | 2, `error_path` "current" (D_w = 1) | "previous" (D_w = 0) of eq. (24);
    `key` is "mode-models-error_path"."""

    @property
    def mode(self) -> str: ...

    @property
    def models(self) -> int: ...

    @property
    def error_path(self) -> str: ...

    @property
    def key(self) -> str: ...

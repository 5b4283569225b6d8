"""What a design is for: a scheme, the three choices of the paper's comparison (docs/design.md, section 1.7).

A leaf of the engine: `controller.Design`, the structures and the stepper name a scheme by this protocol, and
the spec's validated `spec.Scheme` (checked against the registered structures) is one. So the structures,
which the spec validates against, need not import the spec.
"""

from __future__ import annotations

from typing import Protocol

__all__ = ["CHOICES", "Scheme"]

CHOICES: dict[str, dict[str, object]] = {
    "mode": {
        "label": "Mode",
        "values": {
            "ilc": {"text": "ILC", "help": "plant reset to its initial state between trials"},
            "rc": {"text": "RC", "help": "no reset: periods follow each other"},
        },
    },
    "models": {
        "label": "Models",
        "values": {
            "2": {"text": "2", "help": "Φ plus a second model in the estimator (§3)"},
            "1": {"text": "1", "help": "one internal model (§4)"},
        },
    },
    "error_path": {
        "label": "Error path",
        "values": {
            "current": {"text": "current", "help": "current-error feedback, D_w = 1"},
            "previous": {"text": "previous", "help": "previous-error feedforward, D_w = 0"},
        },
    },
}
"""What a user interface calls each choice and each of its values, with what it means (`catalog`'s `labels`)."""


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

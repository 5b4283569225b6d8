"""One trial's signals as the viewer uses them, parsed from the trial body of the REST API."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import numpy.typing as npt

AXES = ("x", "y", "z")
"""Axis names in scene order; an axis missing from a run stays at 0."""


@dataclasses.dataclass(frozen=True)
class TrialSignals:
    """Reference, output, error and input of one trial, channel 0 of each axis.

    r, y, e : (N, 3) arrays, columns X, Y, Z, metres; u : (N, 3), the controller's command (input units).
    dt in seconds.
    """

    trial: int
    trials: int
    dt: float
    r: npt.NDArray[np.float64]
    y: npt.NDArray[np.float64]
    e: npt.NDArray[np.float64]
    u: npt.NDArray[np.float64]

    @property
    def samples(self) -> int:
        """N, the samples per trial."""
        return len(self.r)

    @property
    def mse(self) -> float:
        """Mean square error over the trial and the three axes."""
        return float(np.mean(self.e**2))

    @classmethod
    def from_body(cls, body: dict[str, Any]) -> TrialSignals:
        """Parse the body of `GET /api/runs/{id}/trials/{k}` (channel-major arrays)."""
        try:
            axes = body["axes"]
            dt = float(body["dt"])
            trial, trials = int(body["trial"]), int(body["trials"])
        except (KeyError, TypeError) as exc:
            raise ValueError(f"trial body lacks a field: {exc}") from exc
        present = [name for name in AXES if name in axes]
        if not present:
            raise ValueError(f"trial body has none of the axes {AXES}; got {sorted(axes)}")
        n = len(axes[present[0]]["r"][0])
        columns = {key: np.zeros((n, 3)) for key in ("r", "y", "e", "u")}
        for i, name in enumerate(AXES):
            if name not in axes:
                continue
            for key, column in columns.items():
                channel = np.asarray(axes[name][key][0], dtype=np.float64)
                if channel.shape != (n,):
                    raise ValueError(f"axes.{name}.{key}[0] has {channel.shape[0]} samples; expected {n}")
                column[:, i] = channel
        return cls(trial=trial, trials=trials, dt=dt, **columns)

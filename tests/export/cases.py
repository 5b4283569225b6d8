"""The designs every export test steps: the seven schemes on one gantry axis, a band-limited model and a coupled
2x2 plant; and the inputs of two trials (ILC: with its reset between them; RC: one continuous run)."""

from __future__ import annotations

import numpy as np

from ilcrc.engine import design_axes, run
from ilcrc.engine.stepper import Stepper

from ..engine.cases import SCHEMES, coupled_mimo, plant_spec, scheme_id

__all__ = ["CASES", "case_id", "python_inputs", "stepper_outputs", "tolerance"]

_T = np.arange(24) / 24
CASES = [{"scheme": s, "axes": {"y": {}}, "noise": {"std": 1e-5, "seed": 3}} for s in SCHEMES] + [
    {
        "scheme": {"mode": "rc", "models": 2, "error_path": "current"},
        "internal_model": {"harmonics": 8},
        "axes": {"z": {}},
    },
    {
        "scheme": {"mode": "ilc", "models": 1, "error_path": "current"},
        "plant": plant_spec(coupled_mimo(feedthrough=True)),
        "reference": np.column_stack([np.sin(np.pi * _T) ** 2, 0.5 * np.sin(2 * np.pi * _T)]).tolist(),
    },
]
"""The seven variants (N = 200, with measurement noise), RC with a band-limited internal model (H = 8) and
output-injection ILC on a coupled 2x2 plant with D != 0 (two channels per ring)."""


def tolerance(spec: dict) -> float:
    """How close an export's u must be to the Stepper's, relative to its size: 1e-12 (issue 29) for the gantry's
    designs; 5e-12 for the coupled 2x2 plant, whose two-channel sums round in another order in each stepper
    (1.6e-12 measured since its design moved to the structured Riccati route)."""
    return 5e-12 if "plant" in spec else 1e-12


def case_id(spec: dict) -> str:
    extra = "-band-limited" if "internal_model" in spec else "-mimo" if "plant" in spec else ""
    return scheme_id(spec["scheme"]) + extra


def python_inputs(spec: dict, trials: int = 2) -> tuple[str, np.ndarray, np.ndarray]:
    """The axis, and r and y (trials, N, m) of the spec's own simulated run: what a rig would measure."""
    result = run({**spec, "trials": trials})
    ((name, axis),) = result.axes.items()
    r = np.broadcast_to(axis.r, axis.e.shape)
    return name, np.ascontiguousarray(r), r - axis.e


def stepper_outputs(spec: dict, r: np.ndarray, y: np.ndarray) -> np.ndarray:
    """u (trials, N, p) of the Python Stepper fed e = r - y, end_trial() between trials."""
    ((_, des),) = design_axes(spec)
    stepper = Stepper(des)
    u = np.empty((r.shape[0], r.shape[1], des.plant.p))
    for k in range(r.shape[0]):
        if k:
            stepper.end_trial()
        for i in range(r.shape[1]):
            u[k, i] = stepper.step(r[k, i] - y[k, i])
    return u

"""Shared cases for the engine tests: the seven schemes, the Riccati equations their designs solve, and a
coupled MIMO plant."""

from __future__ import annotations

import numpy as np

from ilcrc.engine import design_axes
from ilcrc.engine.plants import Plant
from ilcrc.engine.riccati import LqrSolution, dlqr
from ilcrc.engine.structures import BUILT_IN

SCHEMES = [
    {"mode": structure.mode, "models": structure.models, "error_path": path}
    for structure in BUILT_IN
    for path in structure.error_paths
]
"""Every scheme the paper's structures take (seven)."""


# (mode, models, error_path) of every distinct Riccati structure: 3.1 K and its dual Lo, 3.2 K and Lo,
# 4.1 Ks, 4.2 G (a dual)
STRUCTURES = [
    ("ilc", 2, "current"),
    ("ilc", 2, "previous"),
    ("rc", 2, "current"),
    ("rc", 2, "previous"),
    ("rc", 1, "current"),
    ("ilc", 1, "previous"),
]


def riccati_problems(spec: dict) -> list[tuple[np.ndarray, ...]]:
    """Every (A, B, Q, R) that the design of `spec` hands to dlqr."""
    seen: list[tuple[np.ndarray, ...]] = []

    def recording(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> LqrSolution:
        seen.append((a, b, q, r))
        return dlqr(a, b, q, r)

    design_axes(spec, solver=recording)
    return seen


def scheme_id(scheme: dict) -> str:
    return f"{scheme['mode']}-{scheme['models']}-{scheme['error_path']}"


def coupled_mimo(*, feedthrough: bool = False) -> Plant:
    """A coupled 2x2 plant (m = p = 2), 4 states, stable, optionally with D != 0."""
    a = np.array([[0.9, 0.1, 0.0, 0.0], [-0.1, 0.8, 0.0, 0.05], [0.0, 0.0, 0.7, 0.2], [0.0, 0.0, -0.2, 0.6]])
    b = np.array([[1.0, 0.0], [0.0, 0.3], [0.2, 1.0], [0.0, 0.5]])
    c = np.array([[1.0, 0.0, 0.4, 0.0], [0.3, 0.0, 1.0, 0.2]])
    d = np.array([[0.1, 0.02], [0.0, 0.05]]) if feedthrough else np.zeros((2, 2))
    return Plant(a, b, c, d, dt=0.01)


def plant_spec(plant: Plant) -> dict:
    return {"a": plant.a.tolist(), "b": plant.b.tolist(), "c": plant.c.tolist(), "d": plant.d.tolist(), "dt": plant.dt}

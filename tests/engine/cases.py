"""Shared cases for the engine tests: the seven schemes and a coupled MIMO plant."""

from __future__ import annotations

import numpy as np

from ilcrc.engine.plants import Plant

SCHEMES = [
    {"mode": "ilc", "models": 2, "error_path": "current"},
    {"mode": "ilc", "models": 2, "error_path": "previous"},
    {"mode": "rc", "models": 2, "error_path": "current"},
    {"mode": "rc", "models": 2, "error_path": "previous"},
    {"mode": "rc", "models": 1, "error_path": "current"},
    {"mode": "ilc", "models": 1, "error_path": "current"},
    {"mode": "ilc", "models": 1, "error_path": "previous"},
]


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

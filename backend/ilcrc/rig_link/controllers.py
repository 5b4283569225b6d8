"""The designed controller of each axis as the bridge runs it: the engine's `Stepper`, or the compiled C99 export
(`ilcrc export --format c`, built as a shared library) through ctypes. Either way one object per axis with

    step(r, y) -> u      e = r - y, one sample
    end_trial()          ILC's reset between trials (RC: nothing)
    snapshot(), restore(s)   the whole state, so that a trial that is stopped leaves no trace in the controller

A compiled library must come from the same spec as the run: its `ilcrc_spec_hash` is checked.
"""

from __future__ import annotations

import ctypes
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from ilcrc.engine import Stepper, design_axes
from ilcrc.engine.loops import LoopState
from ilcrc.engine.problem import AxisProblem

__all__ = ["AxisController", "compiled_controllers", "python_controllers"]


class AxisController(Protocol):
    def step(self, r: np.ndarray, y: np.ndarray) -> np.ndarray: ...

    def end_trial(self) -> None: ...

    def snapshot(self) -> Any: ...

    def restore(self, state: Any) -> None: ...


class _PythonAxis:
    def __init__(self, stepper: Stepper) -> None:
        self.stepper = stepper

    def step(self, r: np.ndarray, y: np.ndarray) -> np.ndarray:
        return self.stepper.step(r - y)

    def end_trial(self) -> None:
        self.stepper.end_trial()

    def snapshot(self) -> LoopState:
        return self.stepper.snapshot()

    def restore(self, state: LoopState) -> None:
        self.stepper.restore(state)


class _CompiledAxis:
    """ilcrc_<axis>_step of the library on a state buffer of `ilcrc_<axis>_state_bytes`."""

    def __init__(self, library: ctypes.CDLL, axis: str, outputs: int, inputs: int) -> None:
        size = ctypes.c_size_t.in_dll(library, f"ilcrc_{axis}_state_bytes").value
        self.state = ctypes.create_string_buffer(size)
        self.r, self.y = (ctypes.c_double * outputs)(), (ctypes.c_double * outputs)()
        self.u = (ctypes.c_double * inputs)()
        self._step = getattr(library, f"ilcrc_{axis}_step")
        self._reset = getattr(library, f"ilcrc_{axis}_reset")
        getattr(library, f"ilcrc_{axis}_init")(self.state)

    def step(self, r: np.ndarray, y: np.ndarray) -> np.ndarray:
        self.r[:], self.y[:] = r.tolist(), y.tolist()
        self._step(self.state, self.r, self.y, self.u)
        return np.array(self.u[:])

    def end_trial(self) -> None:
        self._reset(self.state)

    def snapshot(self) -> bytes:
        return self.state.raw

    def restore(self, state: bytes) -> None:
        ctypes.memmove(self.state, state, len(state))


def python_controllers(spec: dict[str, Any]) -> list[tuple[AxisProblem, AxisController]]:
    """Each axis's problem and its Stepper."""
    return [(problem, _PythonAxis(Stepper(des))) for problem, des in design_axes(spec)]


def compiled_controllers(
    library: Path, problems: list[AxisProblem], spec_hash: str
) -> list[tuple[AxisProblem, AxisController]]:
    """Each axis's problem and the library's step for it; ValueError if the library is another spec's or lacks an
    axis."""
    lib = ctypes.CDLL(str(Path(library).resolve()))
    try:
        found = ctypes.string_at(ctypes.addressof(ctypes.c_char.in_dll(lib, "ilcrc_spec_hash"))).decode()
    except ValueError:
        raise ValueError(f"{library} is not an ilcrc controller export (no ilcrc_spec_hash)") from None
    if found != spec_hash:
        raise ValueError(f"{library} was exported from spec {found}, not from this run's spec {spec_hash}")
    out: list[tuple[AxisProblem, AxisController]] = []
    for problem in problems:
        try:
            out.append((problem, _CompiledAxis(lib, problem.name, problem.plant.m, problem.plant.p)))
        except AttributeError:
            raise ValueError(f"{library} has no controller for axis {problem.name}") from None
    return out

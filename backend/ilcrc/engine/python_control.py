"""python-control in and out: a `control.TransferFunction` or `control.StateSpace` as a spec's plant, and a
design's controller and closed loop as `control.StateSpace` objects.

In: `plant_spec_of(sys, dt)` turns a system into the spec's own plant form (docs/design.md, section 1.2), so
that the stored spec stays JSON and reads as if it had been typed:

- a SISO transfer function becomes `num`/`den` + `dt` (realised by `tf2ss`, as a typed one is);
- a state-space system becomes `a`/`b`/`c`/`d` + `dt`, inputs and outputs in the system's order;
- a discrete system keeps its sample time; a continuous one is sampled by zero-order hold
  (`control.sample_system(sys, dt, "zoh")`) at the `dt` given beside it.

`spec.PlantSpec` calls it, so wherever a spec takes a plant (the run's `plant`, an axis's `plant`) a system
may stand, alone when discrete or as `{"system": sys, "dt": 0.01}`.

Out: `controller_ss(design)` is the controller of section 3.0, c+ = Ac c + Bc e, u = Cc c + Dc e, from
the error e to the plant input u; `closed_loop_ss(design, plant)` the loop of `closed_loop.py` over
z = [x; c], inputs [r; d] (reference, input disturbance), outputs [y; u; e]. Both are one trial's (one
period's) dynamics: ILC further zeroes the plant states and `Design.controller.reset` at the start of
every trial, which no LTI object carries; its trial 1 starts from z = 0.

`ilcrc.engine` exports `controller_ss` and `closed_loop_ss`; `spec` takes `is_system` and `plant_spec_of`.

python-control is imported where it is used, not with the engine: importing it costs about half a second of
CPU (it imports matplotlib), which every process that never meets a python-control system would pay (the
service and its workers, the CLI). A value can be one only once python-control is imported, so `is_system`
looks in `sys.modules`.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Any

import numpy as np

from .closed_loop import close_loop
from .controller import Design
from .plants import Plant

if TYPE_CHECKING:
    import control

__all__ = ["closed_loop_ss", "controller_ss", "is_system", "plant_of", "plant_spec_of"]


def is_system(value: object) -> bool:
    """Whether `value` is a python-control LTI system."""
    control = sys.modules.get("control")
    return control is not None and isinstance(value, control.LTI)


def plant_spec_of(system: Any, dt: float | None = None) -> dict[str, Any]:
    """The spec's plant form of a python-control `system`: {"num", "den", "dt"} for a SISO transfer function,
    {"a", "b", "c", "d", "dt"} for a state-space one; a continuous system is sampled by zero-order hold at
    `dt`. Raises ValueError (which the spec reports under the plant's field) when no sample time is known,
    or a discrete system's differs from `dt`."""
    import control

    if dt is not None and not (isinstance(dt, int | float) and not isinstance(dt, bool) and 0 < dt < np.inf):
        raise ValueError(f"dt must be a positive, finite sample time in seconds, got {dt!r}")
    if not isinstance(system, control.TransferFunction | control.StateSpace):
        raise ValueError(
            f"a python-control plant must be a TransferFunction or StateSpace, got {type(system).__name__}"
        )
    if system.isctime(strict=True):
        if dt is None:
            raise ValueError(
                "a continuous python-control system needs a sample time for its zero-order hold: "
                'give {"system": sys, "dt": ...}'
            )
        system = control.sample_system(system, dt, method="zoh")
    elif system.dt is True or system.dt is None:  # discrete, or unspecified, with no sample time of its own
        if dt is None:
            raise ValueError('the discrete python-control system has no sample time: give {"system": sys, "dt": ...}')
        system = _with_dt(system, dt)
    elif dt is not None and float(dt) != float(system.dt):
        raise ValueError(f"dt = {dt} differs from the discrete system's sample time {system.dt}")
    sample_time = float(system.dt)
    if isinstance(system, control.TransferFunction):
        if system.ninputs != 1 or system.noutputs != 1:
            raise ValueError(
                f"a {system.noutputs}x{system.ninputs} transfer function: give a MIMO plant as a StateSpace "
                "(control.ss(a, b, c, d, dt)), so that its state coordinates are yours"
            )
        num, den = (np.real_if_close(np.asarray(x[0][0], dtype=complex)) for x in (system.num, system.den))
        return {"num": _floats(num), "den": _floats(den), "dt": sample_time}
    return {k: _floats(np.atleast_2d(getattr(system, k.upper()))) for k in "abcd"} | {"dt": sample_time}


def _with_dt(system: Any, dt: float) -> Any:
    import control

    if isinstance(system, control.TransferFunction):
        return control.tf(system.num, system.den, dt)
    return control.ss(system.A, system.B, system.C, system.D, dt)


def _floats(x: np.ndarray) -> Any:
    if np.iscomplexobj(x):
        raise ValueError("the system has complex coefficients")
    return np.asarray(x, dtype=float).tolist()


def controller_ss(design: Design) -> control.StateSpace:
    """The designed controller from e (m) to u (p), c+ = Ac c + Bc e, u = Cc c + Dc e (section 3.0), at the
    plant's sample time; its states are the internal models' taps and the estimators' states."""
    import control

    ctrl, plant = design.controller, design.plant
    return control.ss(
        ctrl.a,
        ctrl.b,
        ctrl.c,
        ctrl.d,
        plant.dt,
        inputs=_names("e", plant.m),
        outputs=_names("u", plant.p),
        name=f"{design.scheme.key} controller",
    )


def closed_loop_ss(design: Design, plant: Plant | Any | None = None) -> control.StateSpace:
    """The closed loop of `plant` with the designed controller: states z = [x; c], inputs [r; d], outputs
    [y; u; e] (`closed_loop.close_loop`). `plant` is the design's model when None, else the plant simulated
    instead (a `Plant`, such as an `AxisProblem.true_plant`, or a python-control system at the design's
    sample time)."""
    import control

    if plant is None:
        plant = design.plant
    elif is_system(plant):
        plant = plant_of(plant, design.plant.dt)
    if plant.dt != design.plant.dt:
        raise ValueError(f"the plant's sample time {plant.dt} is not the design's {design.plant.dt}")
    loop = close_loop(plant, design.controller)
    m, p = loop.m, loop.p
    return control.ss(
        loop.a,
        loop.bw,
        loop.c,
        loop.dw,
        design.plant.dt,
        inputs=_names("r", m) + _names("d", p),
        outputs=_names("y", m) + _names("u", p) + _names("e", m),
        name=f"{design.scheme.key} closed loop",
    )


def plant_of(system: Any, dt: float | None = None) -> Plant:
    """The engine's `Plant` of a python-control system, realised as the spec would realise it
    (`plant_spec_of`, then `Plant.from_tf` or the matrices as given)."""
    form = plant_spec_of(system, dt)
    if "num" in form:
        return Plant.from_tf(form["num"], form["den"], form["dt"])
    return Plant.of_matrices(form["a"], form["b"], form["c"], form["d"], form["dt"])


def _names(base: str, count: int) -> list[str]:
    return [base] if count == 1 else [f"{base}[{i}]" for i in range(count)]

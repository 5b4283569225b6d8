"""A trial's rig signals again, from the run's spec and its stored y and u (issue 18's run detail): nothing
more is stored for them.

The random ones come from the spec's seeds (`simulate.known_parts`, `simulate.reset_errors`: the streams
the simulation drew): the spec's repeating input disturbance d and the rig's random one, the white and
coloured measurement noise, ILC's reset error. The nonlinear elements' share follows from the stored true
y and controller output u by the kernel's own formulas (`kernel.friction`, `kernel.quantisation`, which
`kernel.step_trial` steps with):
  quantisation  q round(y / q) - y, added to the measurement;
  friction      f = -(coulomb sign(v) + viscous v), v = (y(i) - y(i-1)) / dt, with y(-1) = y(0) - v0 dt for
                ILC (v0 the reset error's velocity) and the previous trial's last y for RC (0 before trial 1);
  saturation    the samples at which the drive's input u_pre(i) = u(i - delay) exceeds the limit (before
                the first `delay` samples: 0 for ILC, whose reset empties the delay, the previous trial's u
                for RC).
So the measured error is e = r - y - (noise + coloured noise + quantisation) and what acts on the axis
beside the drive is d + random disturbance + f (the simulation's `acting`). The drive and the friction alone
(`drive`) are what the 3D view marks (viewer/marks.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..problem import AxisProblem, resolve, white_noise
from ..spec import RunSpec, parse_spec
from .effects import RigSpec
from .kernel import friction, quantisation
from .simulate import known_parts, reset_errors

__all__ = ["Drive", "Stored", "drive", "trial_signals"]

Stored = dict[str, tuple[np.ndarray, np.ndarray]]
"""Per axis the stored (y (N, m), u (N, p)) of one trial."""


def trial_signals(spec: RunSpec | dict[str, Any], k: int, stored: Stored, before: Stored | None) -> dict[str, Any]:
    """Trial k's (1-based) rig signals per axis with rig effects, arrays (N, channels): `disturbance`,
    `random_disturbance`, `noise`, `coloured_noise`, and where on `quantisation`, `friction`, `saturated`
    (bool) and `reset_error` ({position, velocity} per output, ILC). `stored` holds trial k's y and u,
    `before` trial k - 1's (RC only; None for its first trial and for ILC). A classical baseline family has
    none: its spec refuses them."""
    if isinstance(spec, dict) and spec["scheme"].get("family", "internal-model") != "internal-model":
        return {}  # a baseline stored while its spec still took a rig, which its simulation never applied
    parsed = parse_spec(spec)
    ilc = parsed.scheme.mode == "ilc"
    axes: dict[str, Any] = {}
    for problem in resolve(parsed).axes:
        if problem.rig is None:
            continue
        y, u = stored[problem.name]
        last = None if ilc or before is None else before[problem.name]
        axes[problem.name] = _axis(problem, problem.rig, parsed.trials, k, ilc, y, u, last)
    return axes


def _axis(
    problem: AxisProblem,
    rig: RigSpec,
    trials: int,
    k: int,
    ilc: bool,
    y: np.ndarray,
    u: np.ndarray,
    last: tuple[np.ndarray, np.ndarray] | None,
) -> dict[str, Any]:
    noise = white_noise(problem, trials) if problem.noise_std > 0 else None
    out: dict[str, Any] = {name: part[k - 1] for name, part in known_parts(problem, rig, trials, noise).items()}
    x0, v0 = reset_errors(problem, rig, trials, ilc)
    if x0 is not None:
        out["reset_error"] = {"position": problem.true_plant.c @ x0[k - 1], "velocity": v0[k - 1]}
    if rig.quantisation is not None:
        out["quantisation"] = quantisation(rig.quantisation.step, y)
    if rig.friction is not None or rig.saturation is not None:
        effects = drive(problem, trials, k, y, u, last, ilc=ilc)
        if effects.friction is not None:
            out["friction"] = effects.friction
        if effects.saturated is not None:
            out["saturated"] = effects.saturated
    return out


@dataclass(frozen=True)
class Drive:
    """One trial's drive and friction on one axis as `kernel.step_trial` had them (the module's formulas),
    arrays (N, channels): `output` the drive's output clip(u_pre, -limit, limit) (the rate limit is not
    replayed: it needs the drive's own output, which for RC carries over every trial), `saturated` the
    samples with |u_pre| > limit (None without saturation), `velocity` v and `friction` f (None without
    friction)."""

    output: np.ndarray
    saturated: np.ndarray | None
    velocity: np.ndarray
    friction: np.ndarray | None


def drive(
    problem: AxisProblem,
    trials: int,
    k: int,
    y: np.ndarray,
    u: np.ndarray,
    last: tuple[np.ndarray, np.ndarray] | None,
    *,
    ilc: bool,
) -> Drive:
    """Trial k's (1-based, of `trials`) drive and friction on `problem`'s axis from its stored true y (N, m)
    and controller output u (N, p), all channels or the first ones (input c pairs with output c). Before
    sample 0: for ILC, y(-1) = y(0) - v0 dt (v0 the reset error's velocity, from the spec's seed) and an empty
    delay (the reset zeroes it); for RC, `last` = trial k - 1's (y, u), None only for trial 1 (at rest)."""
    if not ilc and k > 1 and last is None:
        raise ValueError(f"RC's trial {k} carries trial {k - 1}'s y and u: pass them as `last`")
    rig = problem.rig or RigSpec()
    dt = problem.plant.dt
    carried = None if ilc else last
    if ilc:
        _, v0 = reset_errors(problem, rig, trials, ilc)
        y_before = y[:1] - v0[k - 1, : y.shape[1]] * dt
    else:
        y_before = np.zeros_like(y[:1]) if carried is None else carried[0][-1:]
    v = np.diff(np.vstack([y_before, y]), axis=0) / dt
    delay = rig.delay.samples if rig.delay is not None else 0
    head = np.zeros((delay, u.shape[1])) if carried is None else carried[1][u.shape[0] - delay :]
    u_pre = np.vstack([head, u])[: u.shape[0]]
    limit = rig.saturation.limit if rig.saturation is not None else np.inf
    force = None if rig.friction is None else friction(rig.friction.coulomb, rig.friction.viscous, v)
    return Drive(
        output=np.clip(u_pre, -limit, limit),
        saturated=np.abs(u_pre) > limit if rig.saturation is not None else None,
        velocity=v,
        friction=force,
    )

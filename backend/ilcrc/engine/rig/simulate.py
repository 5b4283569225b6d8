"""Trials of the designed controllers on the rig: the linear part by its trial map, the nonlinear elements
stepped sample by sample.

The loop of `chain.closed_loop` is LTI within a trial: from its state z0 at the start of trial k, its
outputs and z_N are affine in z0 and in the trial's inputs [b; a], computed by the same trial maps as the
linear simulation (`delay_lines`, else `simulate.loop_map`) over the whole state (ILC's reset is applied
here: the reset states of z_N zeroed, the plant's set to the reset error). The known parts of b and a
(noise, the repeating and random disturbances) are known before the trial. The nonlinear parts are found
in time order by `kernel.step_trial`: at sample i, y(i) and u_pre(i) are the free response (of z0 and the
reference: `obs` z0 + `free`) plus the inputs so far through the loop's impulse responses h, and the
elements give b(i) and a(i). The trial is then the trial map with all its inputs. With no nonlinear
element nothing is stepped; with neutral ones the stepped run is the linear simulation to rounding
(tests/engine/test_rig.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..controller import Design
from ..delay_lines import DelayLineMap, DelayLineTrial, delay_line_map
from ..errors import SimulationError
from ..problem import AxisProblem
from ..simulate import LoopMap, TrialMap, loop_map
from .chain import closed_loop
from .effect import registered
from .effects import RigSpec
from .kernel import step_trial
from .signals import reset_states, rng_for

__all__ = ["RigSimulation", "known_parts", "reset_errors"]


@dataclass
class _Loop:
    """A rig loop's trial map and, for stepping, its impulse responses from [b; a] to [y; u_pre]."""

    lmap: DelayLineMap | LoopMap
    reset: np.ndarray
    h: np.ndarray | None  # (N, m + p, m + p): h[lag, row, input]
    obs: np.ndarray | None  # (N (m + p), order): y, u_pre of every sample from the initial state


@dataclass
class _Axis:
    """One axis: its loop, trial map, the known inputs of every trial (trials, N, m + p), its reset errors."""

    problem: AxisProblem
    rig: RigSpec
    loop: _Loop
    tmap: DelayLineTrial | TrialMap
    known: np.ndarray
    x0: np.ndarray | None
    v0: np.ndarray
    z: np.ndarray
    u_last: np.ndarray
    y_last: np.ndarray
    free: np.ndarray | None  # (N, m + p): y, u_pre of the reference from rest


class RigSimulation:
    """`advance(k)` runs trial k of every axis; `outs[j]` holds axis j's [y, u, e] (trials, N, 2m + p),
    `applied[j]` the drive's output u_a, `acting[j]` what acts on the axis beside it (the disturbances and
    friction), `saturated[j]` per trial the fraction of samples at which the drive clipped."""

    def __init__(
        self, designed: list[tuple[AxisProblem, Design]], trials: int, noises: list[np.ndarray | None], *, ilc: bool
    ) -> None:
        self.ilc = ilc
        loops: dict[tuple[int, bytes], _Loop] = {}
        self.axes: list[_Axis] = []
        for (problem, des), noise in zip(designed, noises, strict=True):
            rig = problem.rig or RigSpec()
            key = (id(des), _loop_key(problem, rig))
            if key not in loops:
                loops[key] = _rig_loop(problem, rig, des, stepped=rig.nonlinear)
            loop = loops[key]
            if rig.nonlinear and loop.h is None:
                loop = loops[key] = _rig_loop(problem, rig, des, stepped=True)
            tmap = loop.lmap.with_input(np.hstack([problem.reference, np.zeros_like(problem.disturbance)]))
            x0, v0 = reset_errors(problem, rig, trials, ilc)
            m, p = problem.plant.m, problem.plant.p
            self.axes.append(
                _Axis(
                    problem,
                    rig,
                    loop,
                    tmap,
                    _known(problem, rig, trials, noise),
                    x0,
                    v0,
                    z=np.zeros(loop.reset.size),
                    u_last=np.zeros(p),
                    y_last=np.zeros(m),
                    free=_free(tmap, loop, m, p),
                )
            )
        self.outs = [
            np.empty((trials, a.problem.n_samples, 2 * a.problem.plant.m + a.problem.plant.p)) for a in self.axes
        ]
        self.applied = [np.empty((trials, a.problem.n_samples, a.problem.plant.p)) for a in self.axes]
        self.acting = [np.empty((trials, a.problem.n_samples, a.problem.plant.p)) for a in self.axes]
        self.saturated = [np.zeros(trials) for _ in self.axes]

    def method(self, j: int) -> str:
        """How axis j was simulated: its nonlinear elements stepped, or the rig's loop by its trial map."""
        return "rig, stepped" if self.axes[j].rig.nonlinear else "rig, " + self.axes[j].loop.lmap.method

    def rig_signals(self, j: int) -> dict[str, np.ndarray]:
        """Axis j's drive output, what acts on the axis beside it, and the fraction of samples clipped."""
        return {"applied": self.applied[j], "acting": self.acting[j], "saturated": self.saturated[j]}

    def advance(self, k: int) -> None:
        """Trial k (0-based) of every axis."""
        for j, a in enumerate(self.axes):
            m, p = a.problem.plant.m, a.problem.plant.p
            z0 = a.z.copy()
            if self.ilc:
                z0[a.loop.reset] = 0.0
                if a.x0 is not None:
                    z0[: a.problem.plant.n] = a.x0[k]
            inputs = a.known[k]
            if a.rig.nonlinear:
                inputs = inputs + self._step(k, j, z0)
            try:
                out, a.z = a.tmap.advance(z0, inputs)
            except SimulationError as exc:
                raise SimulationError(f"axes.{a.problem.name}", f"trial {k + 1}: {exc.message}") from None
            self.outs[j][k] = out[:, : 2 * m + p]
            u_pre = out[:, 2 * m + p :]
            if not a.rig.nonlinear:
                self.applied[j][k] = u_pre
            self.acting[j][k] = inputs[:, m:] - (self.applied[j][k] - u_pre)

    def _step(self, k: int, j: int, z0: np.ndarray) -> np.ndarray:
        """The inputs (N, m + p) the nonlinear elements of axis j add in trial k from the state z0
        (`kernel.step_trial`)."""
        a = self.axes[j]
        m, p, dt = a.problem.plant.m, a.problem.plant.p, a.problem.plant.dt
        rig, loop = a.rig, a.loop
        assert loop.h is not None and loop.obs is not None and a.free is not None
        free = a.free + (loop.obs @ z0).reshape(a.free.shape)  # y, u_pre of the reference and z0
        if self.ilc:  # from rest, the first sample moving at the reset error's v0
            a.u_last, a.y_last = np.zeros(p), free[0, :m] + loop.h[0, :m] @ a.known[k, 0] - a.v0[k] * dt
        found, drive = step_trial(
            free,
            loop.h,
            a.known[k],
            m,
            rig.quantisation.step if rig.quantisation else 0.0,
            rig.rate_limit.rate * dt if rig.rate_limit else np.inf,
            rig.saturation.limit if rig.saturation else np.inf,
            rig.friction.coulomb if rig.friction else 0.0,
            rig.friction.viscous if rig.friction else 0.0,
            dt,
            a.u_last,
            a.y_last,
        )
        self.applied[j][k] = drive[:, p:]
        limit = rig.saturation.limit if rig.saturation else np.inf
        self.saturated[j][k] = np.mean(np.any(np.abs(drive[:, :p]) > limit, axis=1))
        return found


def _rig_loop(problem: AxisProblem, rig: RigSpec, des: Design, *, stepped: bool) -> _Loop:
    """The trial map of the rig's loop over the whole state (ILC's reset applied by the caller) and, when
    `stepped`, T and h from [b; a] to [y; u_pre]."""
    loop = closed_loop(problem.true_plant, rig, des.controller)
    n, m, p = problem.n_samples, problem.plant.m, problem.plant.p
    lmap = delay_line_map(loop, n, ilc=False) or loop_map(loop, n, ilc=False, noise=True)
    if not stepped:
        return _Loop(lmap, loop.reset, None, None)
    kin = m + p
    zero = lmap.with_input(np.zeros((n, kin)))
    h = np.empty((n, kin, kin))  # h[lag, row read, input]
    read = np.r_[0:m, 2 * m + p : 2 * m + 2 * p]
    for col in range(kin):
        unit = np.zeros((n, kin))
        unit[0, col] = 1.0
        h[:, :, col] = zero.advance(np.zeros(loop.order), unit)[0][:, read]
    obs = np.empty((n, kin, loop.order))
    obs[0] = loop.c[read]
    for i in range(1, n):
        obs[i] = obs[i - 1] @ loop.a
    return _Loop(lmap, loop.reset, np.ascontiguousarray(h), obs.reshape(n * kin, loop.order))


def _free(tmap: DelayLineTrial | TrialMap, loop: _Loop, m: int, p: int) -> np.ndarray | None:
    """y, u_pre (N, m + p) of the reference alone from rest, for the stepped loops."""
    if loop.h is None:
        return None
    out, _ = tmap.advance(np.zeros(loop.reset.size), np.zeros((loop.h.shape[0], m + p)))
    return np.ascontiguousarray(out[:, np.r_[0:m, 2 * m + p : 2 * m + 2 * p]])


def _loop_key(problem: AxisProblem, rig: RigSpec) -> bytes:
    plant = problem.true_plant
    chain = rig.model_dump_json(include={"delay", "resonance"}).encode()
    return chain + b"".join(np.ascontiguousarray(x).tobytes() for x in (plant.a, plant.b, plant.c, plant.d))


def known_parts(problem: AxisProblem, rig: RigSpec, trials: int, noise: np.ndarray | None) -> dict[str, np.ndarray]:
    """The inputs known before the run, per trial, by source: on the measurement (trials, N, m) the white
    `noise` and every registered effect that adds to it, after the drive (trials, N, p) the spec's repeating
    disturbance and every effect that adds there (zeros where off), each from its own stream every time
    (`signals.rng_for`)."""
    n, m, p, dt = problem.n_samples, problem.plant.m, problem.plant.p, problem.plant.dt
    parts = {
        "noise": np.zeros((trials, n, m)) if noise is None else noise,
        "disturbance": np.broadcast_to(problem.disturbance, (trials, n, p)),
    }
    for effect in registered():
        if effect.signal is None:
            continue
        channels = m if effect.adds_to == "measurement" else p
        params = rig.effect(effect.name)
        parts[effect.name] = (
            np.zeros((trials, n, channels))
            if params is None
            else effect.signal(rng_for(rig.seed, problem.name, effect.name), params, trials, n, channels, dt)
        )
    return parts


def _known(problem: AxisProblem, rig: RigSpec, trials: int, noise: np.ndarray | None) -> np.ndarray:
    """The known inputs [b, a] per trial (trials, N, m + p): b = the white noise and the measurement's parts,
    a = the repeating disturbance and the parts after the drive (`known_parts`)."""
    parts = known_parts(problem, rig, trials, noise)
    b = parts["noise"] + sum(parts[e.name] for e in registered() if e.adds_to == "measurement")
    a = parts["disturbance"] + sum(parts[e.name] for e in registered() if e.adds_to == "input")
    return np.concatenate([b, a], axis=2)


def reset_errors(problem: AxisProblem, rig: RigSpec, trials: int, ilc: bool) -> tuple[np.ndarray | None, np.ndarray]:
    """ILC's reset error per trial (x0, v0), or None and zero velocities (RC, or no reset error)."""
    effect = rig.reset_error
    if not ilc or effect is None:
        return None, np.zeros((trials, problem.plant.m))
    rng = rng_for(rig.seed, problem.name, "reset_error")
    return reset_states(
        rng, problem.true_plant, trials, position_std=effect.position_std, velocity_std=effect.velocity_std
    )

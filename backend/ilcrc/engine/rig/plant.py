"""One axis of the simulated rig stepped a sample at a time, the controller outside: what `ilcrc rig simulate` puts
behind the UDP protocol (issue 29), with the physics of the in-process rig simulation (`simulate`, `kernel`).

Per sample i of trial k, with x the state of the plant after the drive (the true plant and the resonance, P R of
`chain.rig_plant`), the measurement comes first and the controller's u(i) is applied after it:

    measure:  y = C x (the true position; D = 0),  y_meas = y + noise + coloured noise + (q round(y/q) - y)
    apply u:  u_pre = u(i - delay)                                       (the delay register; 0 before it fills)
              u_a = clip(clip(u_pre, u_a(i-1) -+ rate dt), -+ limit)      (rate limit, then saturation)
              f = -(coulomb sign(v) + viscous v),  v = (y(i) - y(i-1)) / dt, no Coulomb force at |v| <= AT_REST
              x <- A x + B (u_a + f + d(i) + random disturbance(k, i))

The known inputs (noise, the disturbances) are drawn from the spec's seeds by the simulation's own functions
(`simulate.known_parts`), and so is ILC's reset error (`simulate.reset_errors`): at the start of every ILC trial
x <- [x0_k; 0], the delay register and the drive's last output are emptied and y(-1) = y(0) - v0_k dt, as in
`simulate.RigSimulation`; RC carries everything over. A spec without rig effects is the linear loop's plant (its
true plant and the spec's disturbance and noise), which also needs D = 0 here: a rig measures y(i) before it is
given u(i).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from ..errors import SpecError
from ..problem import AxisProblem, white_noise
from .chain import rig_plant
from .effects import RigSpec
from .kernel import friction, quantisation
from .simulate import known_parts, reset_errors

__all__ = ["RigPlant"]


class RigPlant:
    """`start_trial(k)`, then per sample `measure()` -> y_meas (m) and `apply(u)` (p); `trials` sets how many
    trials of random inputs are drawn (trial k's inputs do not depend on it)."""

    def __init__(self, problem: AxisProblem, trials: int, *, ilc: bool) -> None:
        plant = problem.true_plant
        if np.any(plant.d != 0):
            raise SpecError(
                f"axes.{problem.name}.plant", "a rig needs a strictly proper plant (D = 0): y(i) would depend on u(i)"
            )
        rig = problem.rig or RigSpec()
        self.name, self.ilc, self.dt = problem.name, ilc, plant.dt
        self.after, _ = rig_plant(plant, rig)
        self.n, self.m, self.p = plant.n, plant.m, plant.p
        noise = white_noise(problem, trials) if problem.noise_std > 0 else None
        parts = known_parts(problem, rig, trials, noise)
        self.on_measurement = parts["noise"] + parts["coloured_noise"]
        self.on_input = parts["disturbance"] + parts["random_disturbance"]
        self.x0, self.v0 = reset_errors(problem, rig, trials, ilc)
        self.step_q = rig.quantisation.step if rig.quantisation else 0.0
        self.rate_dt = rig.rate_limit.rate * plant.dt if rig.rate_limit else np.inf
        self.limit = rig.saturation.limit if rig.saturation else np.inf
        self.coulomb = rig.friction.coulomb if rig.friction else 0.0
        self.viscous = rig.friction.viscous if rig.friction else 0.0
        self.delay = rig.delay.samples if rig.delay else 0
        self.x = np.zeros(self.after.n)
        self.register: deque[np.ndarray] = deque(np.zeros(self.p) for _ in range(self.delay))
        self.u_last, self.y_last = np.zeros(self.p), np.zeros(self.m)
        self.k, self.i = 0, 0
        self.y = np.zeros(self.m)
        self.saturated = 0

    def start_trial(self, k: int) -> None:
        """Trial k (0-based) begins at sample 0: ILC resets the plant to its reset state, RC runs on."""
        self.k, self.i = k, 0
        if not self.ilc:
            return
        self.x = np.zeros(self.after.n)
        if self.x0 is not None:
            self.x[: self.n] = self.x0[k]
        self.register = deque(np.zeros(self.p) for _ in range(self.delay))
        self.u_last = np.zeros(self.p)
        self.y_last = self.after.c @ self.x - self.v0[k] * self.dt

    def measure(self) -> np.ndarray:
        """y_meas of the current sample (the true y stays in `y`)."""
        self.y = self.after.c @ self.x
        measured = self.y + self.on_measurement[self.k, self.i]
        if self.step_q > 0.0:
            measured = measured + quantisation(self.step_q, self.y)
        return measured

    def apply(self, u: np.ndarray) -> None:
        """The controller's u for the current sample drives the plant to the next one."""
        self.register.append(np.asarray(u, dtype=float))
        u_pre = self.register.popleft()
        u_a = np.clip(np.clip(u_pre, self.u_last - self.rate_dt, self.u_last + self.rate_dt), -self.limit, self.limit)
        self.saturated += int(np.any(np.abs(u_pre) > self.limit))
        v = np.zeros(self.p)
        v[: self.m] = (self.y - self.y_last) / self.dt
        force = friction(self.coulomb, self.viscous, v)
        self.x = self.after.a @ self.x + self.after.b @ (u_a + force + self.on_input[self.k, self.i])
        self.u_last, self.y_last = u_a, self.y
        self.i += 1

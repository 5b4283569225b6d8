"""The rig's linear chain and its closed loop with the designed controller.

  u (controller) -> z^-delay -> drive (+ a) -> resonance R(s), ZOH -> true plant -> y,   y_meas = y + b,

so the true plant seen by the controller is P R z^-delay (states [x_plant; x_resonance; x_delay]). Everything
the rig adds after the drive enters as `a` (p channels: the repeating and the random input disturbances,
friction, and the drive's own departure from u: saturation, rate limit); everything it adds to the
measurement as `b` (m channels: white and coloured noise, the encoder's rounding). The loop (`closed_loop`)
is `close_loop`'s with inputs n -> [b; a] and one more output, the drive's input u_pre:
outputs [y; u; e; u_pre].
"""

from __future__ import annotations

import numpy as np

from ..closed_loop import ClosedLoop, close_loop
from ..controller import Controller
from ..plants import Plant
from .effects import RigSpec

__all__ = ["closed_loop", "rig_plant"]


def _series(first: Plant, second: Plant) -> Plant:
    """u -> first -> second, states [x_second; x_first]."""
    a = np.block([[second.a, second.b @ first.c], [np.zeros((first.n, second.n)), first.a]])
    b = np.vstack([second.b @ first.d, first.b])
    c = np.hstack([second.c, second.d @ first.c])
    return Plant(a, b, c, second.d @ first.d, second.dt)


def _delay(samples: int, p: int, dt: float) -> Plant:
    """z^-samples on p channels: a shift register of samples x p states."""
    n = samples * p
    a = np.eye(n, k=-p)
    b = np.vstack([np.eye(p), np.zeros((n - p, p))])
    c = np.hstack([np.zeros((p, n - p)), np.eye(p)])
    return Plant(a, b, c, np.zeros((p, p)), dt)


def _resonance(frequency_hz: float, damping: float, p: int, dt: float) -> Plant:
    """w^2 / (s^2 + 2 zeta w s + w^2) on each of p channels, zero-order hold at dt."""
    from scipy import signal  # here, not at the top: 0.5 s to import (scipy.stats with it)

    w = 2.0 * np.pi * frequency_hz
    ad, bd, cd, dd, _ = signal.cont2discrete(signal.tf2ss([w * w], [1.0, 2.0 * damping * w, w * w]), dt)
    eye = np.eye(p)
    return Plant(np.kron(eye, ad), np.kron(eye, bd), np.kron(eye, cd), np.kron(eye, dd), dt)


def rig_plant(plant: Plant, rig: RigSpec) -> tuple[Plant, Plant]:
    """(the plant after the drive, P R; the whole chain from the controller, P R z^-delay)."""
    after = plant
    if rig.resonance is not None:
        after = _series(_resonance(rig.resonance.frequency_hz, rig.resonance.damping, plant.p, plant.dt), plant)
    if rig.delay is None or rig.delay.samples == 0:
        return after, after
    return after, _series(_delay(rig.delay.samples, plant.p, plant.dt), after)


def closed_loop(plant: Plant, rig: RigSpec, controller: Controller) -> ClosedLoop:
    """The loop of the chain and `controller`, noise inputs [b; a], outputs [y; u; e; u_pre]."""
    after, chain = rig_plant(plant, rig)
    loop = close_loop(chain, controller)
    m, p = plant.m, plant.p
    nc = controller.a.shape[0]
    b_a = np.vstack([after.b, np.zeros((chain.n - after.n + nc, p))])
    if chain.n == after.n:  # no delay: the drive gets u itself
        c_pre, dw_pre, dn_pre = loop.c[m : m + p], loop.dw[m : m + p], loop.dn[m : m + p]
    else:
        c_pre = np.hstack([np.zeros((p, chain.n - p)), np.eye(p), np.zeros((p, nc))])  # the register's last p
        dw_pre, dn_pre = np.zeros((p, loop.dw.shape[1])), np.zeros((p, m))
    dn = np.vstack([loop.dn, dn_pre])
    return ClosedLoop(
        upper=loop.upper,
        ac=loop.ac,
        bc=loop.bc,
        ce=loop.ce,
        bw=loop.bw,
        bn=np.hstack([loop.bn, b_a]),
        c=np.vstack([loop.c, c_pre]),
        dw=np.vstack([loop.dw, dw_pre]),
        dn=np.hstack([dn, np.zeros((dn.shape[0], p))]),
        reset=loop.reset,
        delay_lines=loop.delay_lines,
        m=m,
        p=p,
    )

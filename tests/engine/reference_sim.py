"""An independent, plainly time-stepped simulation of every scheme, written from the equations of
docs/design.md (sections 1.3-1.4 and 3.1-3.4) with the designed gains, sample by sample. It shares nothing
with the engine's controller assembly, closed loop or lifted trial map."""

from __future__ import annotations

import numpy as np

from ilcrc.engine.controller import Design
from ilcrc.engine.plants import Plant

SIMULATED = (("ilc", 2), ("rc", 2), ("rc", 1), ("ilc", 1))
"""The (mode, models) this oracle simulates: Sections 3.1, 3.2, 4.1, 4.2."""


def shift_model(n: int, channels: int, d_w: float) -> tuple[np.ndarray, ...]:
    a = np.zeros((n, n))
    a[np.arange(n - 1), np.arange(1, n)] = 1.0
    a[n - 1, 0] = 1.0
    b = np.zeros((n, 1))
    b[-1] = 1.0
    c = np.zeros((1, n))
    c[0, 0] = 1.0
    k = np.eye(channels)
    return np.kron(k, a), np.kron(k, b), np.kron(k, c), d_w * k


def simulate(des: Design, true: Plant, r: np.ndarray, d: np.ndarray, noise: np.ndarray, trials: int) -> dict:
    """Signals y, u, e of shape (trials, N, channels)."""
    plant, n_samples = des.plant, des.n_samples
    scheme = des.scheme
    d_w = 1.0 if scheme.error_path == "current" else 0.0
    a, b, c, dd = true.a, true.b, true.c, true.d
    n, m, p = plant.n, plant.m, plant.p
    ys, us, es = (np.zeros((trials, n_samples, k)) for k in (m, p, m))
    g = des.gains
    x = np.zeros(n)
    if scheme.mode == "ilc" and scheme.models == 2:
        al, bl, cl, dl = shift_model(n_samples, p, d_w)
        npn = n_samples * p
        aa = np.block([[al, np.zeros((npn, n))], [plant.b @ cl, plant.a]])
        ba = np.vstack([bl, plant.b @ dl])
        ca = np.hstack([plant.d @ cl, plant.c])
        da = plant.d @ dl
        k, lo = g["K"], g["Lo"]
        f = aa - ba @ k - lo @ (ca - da @ k)
        w, xi = np.zeros(npn), np.zeros(npn + n)
        for t in range(trials):
            x[:] = 0.0
            xi[npn:] = 0.0
            for i in range(n_samples):
                ut = -k @ xi
                u = cl @ w + dl @ ut
                y = c @ x + dd @ (u + d[i])
                e = r[i] - y - noise[t, i]
                x = a @ x + b @ (u + d[i])
                w = al @ w + bl @ ut
                xi = f @ xi - lo @ e
                ys[t, i], us[t, i], es[t, i] = y, u, e
    elif scheme.mode == "rc" and scheme.models == 2:
        ar, br, cr, dr = shift_model(n_samples, m, d_w)
        nm = n_samples * m
        aa = np.block([[ar, -br @ plant.c], [np.zeros((n, nm)), plant.a]])
        ba = np.vstack([-br @ plant.d, plant.b])
        cv = np.hstack([cr, -dr @ plant.c])
        k, lo = g["K"], g["Lo"]
        xr, xi = np.zeros(nm), np.zeros(nm + n)
        for t in range(trials):
            for i in range(n_samples):
                u = -k @ xi
                y = c @ x + dd @ (u + d[i])
                e = r[i] - y - noise[t, i]
                v = cr @ xr + dr @ e
                xr = ar @ xr + br @ e
                xi = (aa - ba @ k) @ xi + lo @ (v - (cv + dr @ plant.d @ k) @ xi)
                x = a @ x + b @ (u + d[i])
                ys[t, i], us[t, i], es[t, i] = y, u, e
    elif scheme.mode == "rc" and scheme.models == 1:
        ar, br, _, _ = shift_model(n_samples, m, 1.0)
        kr, kp, lp = g["Kr"], g["K"], g["Lp"]
        xr, xh = np.zeros(n_samples * m), np.zeros(n)
        for t in range(trials):
            for i in range(n_samples):
                u = kr @ xr + kp @ xh
                y = c @ x + dd @ (u + d[i])
                e = r[i] - y - noise[t, i]
                xr = ar @ xr + br @ e
                xh = plant.a @ xh + plant.b @ u - lp @ (e + plant.c @ xh + plant.d @ u)
                x = a @ x + b @ (u + d[i])
                ys[t, i], us[t, i], es[t, i] = y, u, e
    elif scheme.mode == "ilc" and scheme.models == 1:
        al, _, cl, dl = shift_model(n_samples, p, d_w)
        ll, llp = g["L_l"], g["L'_l"]
        dlu = dl  # ILC has p = m
        xl, xh = np.zeros(n_samples * p), np.zeros(n)
        for t in range(trials):
            x[:] = 0.0
            xh[:] = 0.0
            for i in range(n_samples):
                # u~ = (I - D D_l)^-1 (e + C x_hat), e the measured error of this sample, which itself
                # holds -D_true D_l u~: solve that algebraic loop for u~.
                e0 = r[i] - c @ x - dd @ (cl @ xl + d[i]) - noise[t, i]
                mi = np.linalg.inv(np.eye(m) - plant.d @ dlu)
                ut = np.linalg.solve(np.eye(m) + mi @ dd @ dlu, mi @ (e0 + plant.c @ xh))
                u = cl @ xl + dlu @ ut
                y = c @ x + dd @ (u + d[i])
                e = r[i] - y - noise[t, i]
                xl = al @ xl + ll @ ut
                xh = plant.a @ xh + plant.b @ dlu @ ut - llp @ ut
                x = a @ x + b @ (u + d[i])
                ys[t, i], us[t, i], es[t, i] = y, u, e
    else:
        raise NotImplementedError(f"no reference simulation of {scheme.key}: write one from its equations")
    return {"y": ys, "u": us, "e": es}

"""Trial-to-trial simulation that treats the internal models as delay lines: O(N log N) a trial.

The closed loop's state is z = (R, s): the delay lines R (each internal-model channel, and the
estimator's copy of it, is an N-tap line with the cyclic shift A_w of eq. (23), S^N = I) and the small
remainder s (plant, plant estimate). Everything that couples the lines to the rest is low rank:

  R+ = S R + Gc g,   g = to_g v,   s+ = to_s v,   out = to_out v,   v = [eta; s; x],   eta = Hc R,

with x = [r; d; n] the exogenous input, Hc (h x N_R) the rows that read the lines and Gc (N_R x g) the
columns that write them (both orthonormal; found from the assembled loop, see `_factor`). From a carried
state (R0, s0), R(i) = S^i R0 + (the response from R = 0), so a trial is the zero-line loop driven by
psi(i) = Hc S^i R0 (a circular correlation), x and s0: a causal convolution with the loop's impulse
responses, computed once by stepping the loop N samples, then R(N) = R0 + sum_t S^(N-1-t) Gc g(t) (a
circular convolution) and s(N) from the recorded responses of s. All products are FFTs.

Same interface and the same numbers as `simulate.LoopMap` / `TrialMap` (to rounding), without the closed
loop's N-th power; the lifted matrices of `simulate` stay for the analysis of the trial map.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .closed_loop import ClosedLoop
from .simulate import check_bounded

__all__ = ["DelayLineMap", "DelayLineTrial", "delay_line_map"]

_RANK_TOL = 1e-15
"""Singular values below this fraction of the largest are dropped when compressing couplings."""
_FACTOR_TOL = 1e-13
"""The line-to-line coupling must be reproduced by its low-rank factor to this relative accuracy."""


@dataclass(frozen=True)
class DelayLineMap:
    """The linear trial map of a closed loop with delay lines, from its impulse responses."""

    method = "delay-lines"

    carried: np.ndarray  # indices of the closed-loop states carried from trial to trial
    q: int
    n_samples: int
    n_lines: int
    in_lines: np.ndarray  # positions in the carried vector of the line states (line by line, tap 0 first)
    in_small: np.ndarray  # positions in the carried vector of the carried small states
    read_f: np.ndarray  # rfft of Hc along the taps: (h, L, N // 2 + 1)
    write_f: np.ndarray  # rfft of Gc along the taps: (L, N // 2 + 1, g)
    kernel_f: np.ndarray  # rfft (length 2N) of the responses of [out; g] to [psi; x]: (N + 1, q + g, h + nx)
    from_s0: np.ndarray  # responses of [out; g] to the carried small states: (N, q + g, ns0)
    end_s: np.ndarray | None  # carried small states at N from [psi; x] at every instant: (ns0, N (h + nx))
    end_s0: np.ndarray | None  # ... and from themselves at 0: (ns0, ns0); None when none is carried
    h: int

    def with_input(self, exogenous: np.ndarray) -> DelayLineTrial:
        """The trial map for the periodic exogenous input w = [r, d] of shape (N, m + p)."""
        return DelayLineTrial(self, np.asarray(exogenous, dtype=float))


@dataclass(frozen=True)
class DelayLineTrial:
    """A DelayLineMap with one axis's reference and disturbance; `advance` as `simulate.TrialMap`."""

    lifted: DelayLineMap
    exogenous: np.ndarray  # (N, m + p)

    def advance(self, s: np.ndarray, noise: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """One trial from carried state s: (outputs (N, q), next carried state)."""
        lm, n = self.lifted, self.lifted.n_samples
        lines = s[lm.in_lines].reshape(lm.n_lines, n)
        s0 = s[lm.in_small]
        # psi(i) = Hc S^i R0: (S^i R)[j] = R[j + i], a circular correlation of each read row with its line
        psi = np.fft.irfft(np.einsum("blf,lf->bf", lm.read_f.conj(), np.fft.rfft(lines, axis=1)), n=n, axis=1)
        noise = np.zeros((n, lm.kernel_f.shape[2] - lm.h - self.exogenous.shape[1])) if noise is None else noise
        drive = np.hstack([psi.T, self.exogenous, noise])  # (N, h + nx)
        y = np.fft.irfft(np.einsum("fab,fb->fa", lm.kernel_f, np.fft.rfft(drive, n=2 * n, axis=0)), n=2 * n, axis=0)
        y = y[:n] + lm.from_s0 @ s0
        out, g = y[:, : lm.q], y[:, lm.q :]
        # R(N) = R0 + sum_t S^(N-1-t) Gc g(t): tap j collects (Gc * g)[j - 1], a circular convolution
        written = np.fft.irfft(np.einsum("lfb,fb->lf", lm.write_f, np.fft.rfft(g, axis=0)), n=n, axis=1)
        s_next = np.empty_like(s)
        s_next[lm.in_lines] = (lines + np.roll(written, 1, axis=1)).reshape(-1)
        if lm.end_s is not None:
            s_next[lm.in_small] = lm.end_s @ drive.reshape(-1) + lm.end_s0 @ s0
        check_bounded(s_next)
        return out, s_next


def delay_line_map(loop: ClosedLoop, n_samples: int, *, ilc: bool) -> DelayLineMap | None:
    """The delay-line trial map of `loop` (N = n_samples), or None when its lines are not coupled to the
    rest through a low-rank part (then `simulate.loop_map` is the way)."""
    n = n_samples
    starts = np.asarray(loop.delay_lines, dtype=int)
    if starts.size == 0:
        return None
    n_lines = starts.size
    reg = (starts[:, None] + np.arange(n)).reshape(-1)
    small = np.setdiff1d(np.arange(loop.order), reg)
    a = loop.a
    bx, dx = np.hstack([loop.bw, loop.bn]), np.hstack([loop.dw, loop.dn])
    coupling = a[np.ix_(reg, reg)]
    for line in range(n_lines):  # subtract the shift of every line
        base = line * n
        coupling[base + np.arange(n - 1), base + np.arange(1, n)] -= 1.0
        coupling[base + n - 1, base] -= 1.0
    factor = _factor(coupling)
    del coupling
    if factor is None:
        return None
    u_c, w_c = factor
    k = w_c.shape[0]
    # rows reading the lines: [W; a_SR; c_R] = M Hc;  columns writing them: [U, a_RS, bx_R] = Gc Nw
    m_read, read = _compress_rows(np.vstack([w_c, a[np.ix_(small, reg)], loop.c[:, reg]]))
    n_write_t, write_t = _compress_rows(np.hstack([u_c, a[np.ix_(reg, small)], bx[reg]]).T)
    write, n_write = write_t.T, n_write_t.T
    h, ns = read.shape[0], small.size
    m_w, m_s, m_o = m_read[:k], m_read[k : k + ns], m_read[k + ns :]
    a_ss, c_s = a[np.ix_(small, small)], loop.c[:, small]
    # v = [eta; s; x]
    to_s = np.hstack([m_s, a_ss, bx[small]])
    to_g = np.hstack([n_write[:, :k] @ m_w, n_write[:, k : k + ns], n_write[:, k + ns :]])
    to_out = np.hstack([m_o, c_s, dx])
    carried = np.flatnonzero(~loop.reset) if ilc else np.arange(loop.order)
    small_carried = np.flatnonzero(np.isin(small, carried))
    responses, s_rec = _impulse_responses(read, write, to_s, np.vstack([to_out, to_g]), n, n_lines, h, small_carried)
    q, nx = loop.c.shape[0], bx.shape[1]
    drive_cols = h + nx
    position = {state: i for i, state in enumerate(carried)}
    in_lines = np.array([position[state] for state in reg])
    in_small = np.array([position[state] for state in small[small_carried]], dtype=int)
    end_s = end_s0 = None
    if small_carried.size:
        # s(N) from a unit drive at instant t is the recorded s at lag N - t
        end_s = s_rec[::-1, small_carried, :drive_cols].transpose(1, 0, 2).reshape(small_carried.size, -1)
        end_s0 = s_rec[-1][np.ix_(small_carried, np.arange(drive_cols, responses.shape[2]))]
    return DelayLineMap(
        carried=carried,
        q=q,
        n_samples=n,
        n_lines=n_lines,
        in_lines=in_lines,
        in_small=in_small,
        read_f=np.fft.rfft(read.reshape(h, n_lines, n), axis=2),
        write_f=np.fft.rfft(write.reshape(n_lines, n, -1), axis=1),
        kernel_f=np.fft.rfft(responses[:, :, :drive_cols], n=2 * n, axis=0),
        from_s0=responses[:, :, drive_cols:],
        end_s=end_s,
        end_s0=end_s0,
        h=h,
    )


def _impulse_responses(
    read: np.ndarray,
    write: np.ndarray,
    to_s: np.ndarray,
    to_y: np.ndarray,
    n: int,
    n_lines: int,
    h: int,
    small_carried: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Step the loop from R = 0 for N samples with one column per unit input: psi (h) and x at instant 0,
    then each carried small state as an initial condition. Returns y = [out; g] (N, q + g, J) and s after
    each sample (N, ns, J).

    The lines are rings sharing one head (logical tap j of line l is taps[(head + j) % N, l]); read rows
    and write columns are stored twice along the taps, so the part aligned with the ring is one slice.
    """
    ns = to_s.shape[0]
    nx = to_s.shape[1] - h - ns
    cols = h + nx + small_carried.size
    rows2 = np.tile(read.reshape(h, n_lines, n).transpose(0, 2, 1), (1, 2, 1))  # (h, 2N, L)
    cols2 = np.tile(write.reshape(n_lines, n, -1).transpose(1, 0, 2), (2, 1, 1))  # (2N, L, g)
    taps = np.zeros((n, n_lines, cols))
    flat = taps.reshape(n * n_lines, cols)
    v = np.zeros((h + ns + nx, cols))
    unit = np.zeros((h + ns + nx, cols))
    unit[np.arange(h), np.arange(h)] = 1.0
    unit[h + ns + np.arange(nx), h + np.arange(nx)] = 1.0
    s = np.zeros((ns, cols))
    s[small_carried, h + nx + np.arange(small_carried.size)] = 1.0
    y = np.empty((n, to_y.shape[0], cols))
    s_rec = np.empty((n, ns, cols))
    written = slice(to_y.shape[0] - write.shape[1], None)  # the rows g of y = [out; g]
    for i in range(n):  # the head is at i while reading, at i + 1 once the lines have shifted
        eta = rows2[:, n - i : 2 * n - i, :].reshape(h, -1) @ flat
        v[:h], v[h : h + ns], v[h + ns :] = eta, s, 0.0
        if i == 0:
            v += unit
        y[i] = to_y @ v
        s = to_s @ v
        s_rec[i] = s
        head = (i + 1) % n
        flat += cols2[n - head : 2 * n - head].reshape(n * n_lines, -1) @ y[i, written]
    return y, s_rec


def _factor(coupling: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """coupling = U W with U (n x k), W (k x n) of the smallest rank that reproduces it to _FACTOR_TOL, by a
    randomised range finder with a fixed seed (deterministic; 16 columns, doubled while at most n / 4);
    None when that does not reproduce it."""
    size = coupling.shape[0]
    norm = float(np.linalg.norm(coupling))
    if norm == 0.0:
        return np.zeros((size, 0)), np.zeros((0, size))
    rng = np.random.default_rng(0)
    width = min(16, size)
    while True:
        basis, _ = np.linalg.qr(coupling @ rng.standard_normal((size, width)))
        w = basis.T @ coupling
        if np.linalg.norm(coupling - basis @ w) <= _FACTOR_TOL * norm:
            u_s, sv, w_t = np.linalg.svd(w, full_matrices=False)
            keep = sv > _RANK_TOL * sv[0]
            return basis @ (u_s[:, keep] * sv[keep]), w_t[keep]
        if 2 * width > size // 4:
            return None
        width *= 2


def _compress_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """rows = M B with B of orthonormal rows spanning the row space (numerical rank): (M, B)."""
    qm, rm = np.linalg.qr(rows.T)
    u_s, sv, w_t = np.linalg.svd(rm, full_matrices=False)
    keep = sv > _RANK_TOL * sv[0] if sv.size and sv[0] > 0 else np.zeros(sv.size, bool)
    return (sv[keep, None] * w_t[keep]).T, (qm @ u_s[:, keep]).T

"""Trial-to-trial simulation that treats the internal models as delay lines: O(N log N) a trial.

The closed loop's state is z = (R, s): the delay lines R (each internal-model channel, and the
estimator's copy of it, is an N-tap line with the cyclic shift A_w of eq. (23), S^N = I) and the small
remainder s (plant, plant estimate). Everything that couples the lines to the rest is low rank:

  R+ = S R + Gc g,   g = to_g v,   s+ = to_s v,   out = to_out v,   v = [eta; s; x],   eta = Hc R,

with x = [r; d; n] the exogenous input, Hc (h x N_R) the rows that read the lines and Gc (N_R x g) the
columns that write them (both orthonormal; found from the assembled loop, see `_factor`). From a carried
state (R0, s0), R(i) = S^i R0 + (the response from R = 0), so a trial is the zero-line loop driven by
psi(i) = Hc S^i R0 (a circular correlation), x and s0: a causal convolution with the loop's impulse
responses, computed once by stepping the zero-line loop N samples (`zero_line`), then
R(N) = R0 + sum_t S^(N-1-t) Gc g(t) (a circular convolution) and s(N) from the recorded responses of s.
All products are FFTs. `DelayLineTrial.trials` runs a block of trials with R kept as its spectrum (four
FFTs a trial), or, below `DENSE_BELOW` carried states, by the dense map Phi and one batched step for the
outputs; `trials_together` runs several axes' maps of the same shapes as one batch (docs/design.md,
section 4.4).

Same interface and the same numbers as `simulate.LoopMap` / `TrialMap` (to rounding), without the closed
loop's N-th power; the lifted matrices of `simulate` stay for the analysis of the trial map.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .closed_loop import ClosedLoop
from .simulate import TrialMap, check_bounded
from .zero_line import zero_line_loop

__all__ = ["DelayLineMap", "DelayLineTrial", "delay_line_map", "trials_together"]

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
    read_f: np.ndarray  # conj(rfft) of Hc along the taps: (h, L, N // 2 + 1)
    write_f: np.ndarray  # rfft along the taps of Gc shifted by one tap (it enters the tail tap): (L, g, N // 2 + 1)
    kernel_f: np.ndarray  # rfft (length 2N) of the responses of [out; g] to [psi; x]: (q + g, h + nx, N + 1)
    from_s0: np.ndarray  # responses of [out; g] (channel by channel) to the carried small states: (ns0, (q + g) N)
    end_s: np.ndarray | None  # carried small states at N from [psi; x] (channel by channel): ((h + nx) N, ns0)
    end_s0: np.ndarray | None  # ... and from themselves at 0: (ns0, ns0); None when none is carried
    h: int

    def with_input(self, exogenous: np.ndarray) -> DelayLineTrial:
        """The trial map for the periodic exogenous input w = [r, d] of shape (N, m + p)."""
        return DelayLineTrial(self, np.asarray(exogenous, dtype=float))


@dataclass(frozen=True)
class DelayLineTrial:
    """A DelayLineMap with one axis's reference and disturbance; `advance` and `trials` as `simulate.TrialMap`."""

    lifted: DelayLineMap
    exogenous: np.ndarray  # (N, m + p)

    def advance(self, s: np.ndarray, noise: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """One trial from carried state s: (outputs (N, q), next carried state)."""
        outs, states = self.trials(s, 1, None if noise is None else noise[None])
        check_bounded(states)
        return outs[0], states[0]

    def trials(self, s: np.ndarray, count: int, noise: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """`count` trials from carried state s, noise (count, N, .) or None: (outputs (count, N, q), the
        carried state after each (count, nJ)). Trial by trial `_Lines.step` (four FFTs), or, below
        `DENSE_BELOW` carried states, the dense trial map Phi on the state and one batched step for the
        outputs."""
        if not _by_dense_map(s, count):
            return _fft_trials([self], [s], count, [noise])[0]
        inputs = self._inputs(count, noise)
        lines = _Lines([self.lifted], inputs[None])  # one row per trial's inputs (or one for all)
        with np.errstate(over="ignore", invalid="ignore"):
            states = np.empty((count + 1, s.size))
            states[0] = s
            phi = _Lines([self.lifted], None).after(np.eye(s.size))[0].T
            driven = lines.after(np.zeros((len(inputs), s.size)))[0]
            for k in range(count):
                states[k + 1] = phi @ states[k] + driven[min(k, len(driven) - 1)]
            return lines.after(states[:count])[1], states[1:]

    def _inputs(self, count: int, noise: np.ndarray | None) -> np.ndarray:
        """[r; d; n] of each trial, channel-major (count, nx, N); one row for all when there is no noise."""
        lm = self.lifted
        exo = self.exogenous.T
        n_noise = lm.kernel_f.shape[1] - lm.h - exo.shape[0]
        if noise is None:
            return np.concatenate([exo, np.zeros((n_noise, lm.n_samples))])[None]
        return np.concatenate([np.broadcast_to(exo, (count, *exo.shape)), noise.transpose(0, 2, 1)], axis=1)


def trials_together(
    maps: Sequence[DelayLineTrial | TrialMap],
    states: Sequence[np.ndarray],
    count: int,
    noises: Sequence[np.ndarray | None],
) -> list[tuple[np.ndarray, np.ndarray]]:
    """`trials(states[j], count, noises[j])` of each map j. Delay-line maps alike (a run's axes: `_alike`) go
    as one batch, a row per map: each FFT of `_Lines.step` is then one call for every axis (a trial at N = 200
    is mostly numpy's cost per call)."""
    alike = _alike(maps, states, count, noises)
    if alike is None:
        return [tmap.trials(s, count, noise) for tmap, s, noise in zip(maps, states, noises, strict=True)]
    return _fft_trials(alike, states, count, noises)


def _alike(
    maps: Sequence[DelayLineTrial | TrialMap],
    states: Sequence[np.ndarray],
    count: int,
    noises: Sequence[np.ndarray | None],
) -> list[DelayLineTrial] | None:
    """The maps, if their trials can go as one batch of `_Lines` rows: all delay-line maps, above DENSE_BELOW
    (`DelayLineTrial.trials`), each array of the same shape, the same carried states, all with noise or none."""
    batch = [tmap for tmap in maps if isinstance(tmap, DelayLineTrial)]
    if len(batch) < len(maps) or _by_dense_map(states[0], count) or len({n is None for n in noises}) > 1:
        return None
    first = batch[0].lifted
    for tmap in batch[1:]:
        lm = tmap.lifted
        if any(np.shape(getattr(lm, name)) != np.shape(getattr(first, name)) for name in _KERNELS) or not all(
            np.array_equal(getattr(lm, name), getattr(first, name)) for name in ("carried", "in_lines", "in_small")
        ):
            return None
    return batch


def _fft_trials(
    maps: Sequence[DelayLineTrial],
    states: Sequence[np.ndarray],
    count: int,
    noises: Sequence[np.ndarray | None],
) -> list[tuple[np.ndarray, np.ndarray]]:
    """The trials of maps alike (`_alike`) by `_Lines.step`, a row per map."""
    lifted = [tmap.lifted for tmap in maps]
    lm, rows = lifted[0], len(maps)
    inputs = np.stack([tmap._inputs(count, noise) for tmap, noise in zip(maps, noises, strict=True)], axis=1)
    lines = _Lines(lifted, inputs)
    with np.errstate(over="ignore", invalid="ignore"):
        lines_f, s0 = lines.split(np.stack(states))
        outs = np.empty((rows, count, lm.n_samples, lm.q))
        lines_after = np.empty((count, *lines_f.shape), dtype=complex)
        s0s = np.empty((count, *s0.shape))
        for k in range(count):
            lines_f, s0, out = lines.step(lines_f, s0, k)
            outs[:, k], lines_after[k], s0s[k] = out, lines_f, s0
        after = lines.join(lines_after.reshape(count * rows, *lines_f.shape[1:]), s0s.reshape(count * rows, -1))
    after = after.reshape(count, rows, -1)
    return [(outs[j], after[:, j]) for j in range(rows)]


DENSE_BELOW = 300
"""Below this many carried states the trials apply the dense trial map Phi (one matrix-vector product a
trial, after building Phi from the carried states' unit vectors); above, the FFTs of `_Lines.step`."""


def _by_dense_map(s: np.ndarray, count: int) -> bool:
    """Whether `count` trials from the carried state s go by the dense trial map (`DENSE_BELOW`)."""
    return s.size < DENSE_BELOW and count > 1


_KERNELS = ("read_f", "write_f", "kernel_f", "from_s0", "end_s", "end_s0")
"""The arrays of a DelayLineMap that `_Lines` applies: one per row when rows are several maps."""


class _Lines:
    """One trial of delay-line loops for a batch of rows, each row's carried state as the rfft of its lines
    (k, L, N // 2 + 1) and its small carried states (k, ns0). `lifted` holds one map for every row, or one a
    row (the same shapes and carried states); `inputs` (T, R, nx, N) are the rows' [r; d; n] in trial t (R = 1:
    the same for every row; T = 1: the same in every trial, whose responses are then made once), None for none.
    """

    def __init__(self, lifted: Sequence[DelayLineMap], inputs: np.ndarray | None) -> None:
        lm = lifted[0]
        n_s0, n, h = lm.in_small.size, lm.n_samples, lm.h
        drive = h + (0 if inputs is None else inputs.shape[2])
        self.lm, self.inputs = lm, inputs
        self.read_f = _stacked(lifted, "read_f")
        self.write_f = _stacked(lifted, "write_f")
        self.kernel_f = _stacked(lifted, "kernel_f")[:, :, :drive]
        self.from_s0 = _stacked(lifted, "from_s0")
        self.end_drive = np.zeros((1, drive * n, n_s0))
        self.end_s0 = np.zeros((1, n_s0, n_s0))
        if lm.end_s is not None and lm.end_s0 is not None:
            self.end_drive = _stacked(lifted, "end_s")[:, : drive * n]
            self.end_s0 = _stacked(lifted, "end_s0").transpose(0, 2, 1)
        self.fixed_y: np.ndarray | float = 0.0
        self.fixed_s: np.ndarray | float = 0.0
        if inputs is not None and len(inputs) == 1:
            # the same inputs in every trial (no noise): their share of [out; g] and of s(N), once for all trials
            fixed = inputs[0]
            self.fixed_y = _causal(self.kernel_f[:, :, h:], fixed, n)
            self.fixed_s = _rows_times(fixed.reshape(len(fixed), -1), self.end_drive[:, h * n :])
            self.inputs, self.kernel_f, self.end_drive = None, self.kernel_f[:, :, :h], self.end_drive[:, : h * n]

    def split(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lm = self.lm
        lines = states[:, lm.in_lines].reshape(len(states), lm.n_lines, lm.n_samples)
        return np.fft.rfft(lines), states[:, lm.in_small]

    def join(self, lines_f: np.ndarray, s0: np.ndarray) -> np.ndarray:
        lm = self.lm
        states = np.empty((len(s0), lm.carried.size))
        states[:, lm.in_lines] = np.fft.irfft(lines_f, n=lm.n_samples).reshape(len(s0), -1)
        states[:, lm.in_small] = s0
        return states

    def after(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(the carried states at the end of the trial, the outputs (k, N, q)) from `states` (rows), in trial 0."""
        lines_f, s0, out = self.step(*self.split(states), 0)
        return self.join(lines_f, s0), out

    def step(self, lines_f: np.ndarray, s0: np.ndarray, trial: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lines_f, s0) at the end of the trial and its outputs (k, N, q); `trial` picks the trial's inputs."""
        n, q = self.lm.n_samples, self.lm.q
        # psi(i) = Hc S^i R0: (S^i R)[j] = R[j + i], a circular correlation of each read row with its line
        drive = np.fft.irfft((self.read_f * lines_f[:, None]).sum(2), n=n)
        if self.inputs is not None:
            inputs = np.broadcast_to(self.inputs[trial], (len(drive), *self.inputs.shape[2:]))
            drive = np.concatenate([drive, inputs], axis=1)
        y = _causal(self.kernel_f, drive, n) + self.fixed_y  # [out; g]
        if s0.shape[1]:
            y += _rows_times(s0, self.from_s0).reshape(y.shape)
            s0 = (
                _rows_times(drive.reshape(len(drive), -1), self.end_drive) + self.fixed_s + _rows_times(s0, self.end_s0)
            )
        # R(N) = R0 + sum_t S^(N-1-t) Gc g(t): tap j collects (Gc g)[j - 1], a circular convolution
        lines_f = lines_f + (self.write_f * np.fft.rfft(y[:, q:])[:, None]).sum(2)
        return lines_f, s0, y[:, :q].transpose(0, 2, 1)


def _stacked(lifted: Sequence[DelayLineMap], name: str) -> np.ndarray:
    """The maps' array `name` with a leading axis of one per map (for one map a view; several get a copy each,
    even when axes share a map, so that each row's products are those of its axis alone, to the digit)."""
    if len(lifted) == 1:
        return getattr(lifted[0], name)[None]
    return np.stack([getattr(lm, name) for lm in lifted])


def _rows_times(x: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Row k of x (k, i) times m[k] (k, i, j), or every row times m[0] when m holds one: (k, j)."""
    if len(m) == 1:
        return x @ m[0]
    return (x[:, None] @ m)[:, 0]


def _causal(kernel_f: np.ndarray, signals: np.ndarray, n: int) -> np.ndarray:
    """The first N samples of the causal convolution of row k's (a, b) kernel (rfft of length 2N on the last
    axis; (1 or k, a, b, N + 1)) with its signals (k, b, N): (k, a, N)."""
    return np.fft.irfft(np.einsum("...abf,...bf->...af", kernel_f, np.fft.rfft(signals, n=2 * n)), n=2 * n)[..., :n]


def delay_line_map(loop: ClosedLoop, n_samples: int, *, ilc: bool) -> DelayLineMap | None:
    """The delay-line trial map of `loop` (N = n_samples), or None when its lines are not one run of
    controller states coupled to the rest through a low-rank part (then `simulate.loop_map` is the way)."""
    n = n_samples
    starts = np.asarray(loop.delay_lines, dtype=int)
    if starts.size == 0:
        return None
    n_lines = starts.size
    reg = (starts[:, None] + np.arange(n)).reshape(-1)
    small = np.setdiff1d(np.arange(loop.order), reg)
    bx, dx = np.hstack([loop.bw, loop.bn]), np.hstack([loop.dw, loop.dn])
    lines = _as_slice(reg)
    if not isinstance(lines, slice) or lines.start < loop.upper.shape[0]:
        return None
    factor = _factor(_Coupling(loop, lines, n_lines, n))
    if factor is None:
        return None
    u_c, w_c = factor
    k = w_c.shape[0]
    # rows reading the lines: [W; a_SR; c_R] = M Hc;  columns writing them: [U, a_RS, bx_R] = Gc Nw
    m_read, read = _compress_rows(np.vstack([w_c, loop.block(small, reg), loop.c[:, reg]]))
    n_write_t, write_t = _compress_rows(np.hstack([u_c, loop.block(reg, small), bx[reg]]).T)
    write, n_write = write_t.T, n_write_t.T
    h, ns = read.shape[0], small.size
    m_w, m_s, m_o = m_read[:k], m_read[k : k + ns], m_read[k + ns :]
    a_ss, c_s = loop.block(small, small), loop.c[:, small]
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
        end_s = s_rec[::-1, small_carried, :drive_cols].transpose(2, 0, 1).reshape(-1, small_carried.size)
        end_s0 = s_rec[-1][np.ix_(small_carried, np.arange(drive_cols, responses.shape[2]))]
    return DelayLineMap(
        carried=carried,
        q=q,
        n_samples=n,
        n_lines=n_lines,
        in_lines=in_lines,
        in_small=in_small,
        read_f=np.fft.rfft(read.reshape(h, n_lines, n), axis=2).conj(),
        write_f=np.fft.rfft(np.roll(write.reshape(n_lines, n, -1), 1, axis=1), axis=1).transpose(0, 2, 1),
        kernel_f=np.fft.rfft(responses[:, :, :drive_cols].transpose(1, 2, 0), n=2 * n),
        from_s0=responses[:, :, drive_cols:].transpose(2, 1, 0).reshape(-1, responses.shape[1] * n),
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
    """Run the loop from R = 0 for N samples with one column per unit input: psi (h) and x at instant 0,
    then each carried small state as an initial condition. Returns y = [out; g] (N, q + g, J) and s after
    each sample (N, ns, J).

    From R(0) = 0 the lines hold R(i) = sum_(t < i) S^(i-1-t) Gc g(t), so eta(i) = Hc R(i) is the causal
    convolution of g with Lambda(j) = Hc S^j Gc (h x g; a circular correlation of the read rows with the
    write columns, by FFT); `zero_line.zero_line_loop` steps the rest.
    """
    ns = to_s.shape[0]
    nx = to_s.shape[1] - h - ns
    cols = h + nx + small_carried.size
    read_f = np.fft.rfft(read.reshape(h, n_lines, n), axis=2)
    write_f = np.fft.rfft(write.reshape(n_lines, n, -1), axis=1)
    lam = np.fft.irfft(np.einsum("blf,lfa->fba", read_f.conj(), write_f), n=n, axis=0)  # (N, h, g)
    unit = np.zeros((h + ns + nx, cols))
    unit[np.arange(h), np.arange(h)] = 1.0
    unit[h + ns + np.arange(nx), h + np.arange(nx)] = 1.0
    s = np.zeros((ns, cols))
    s[small_carried, h + nx + np.arange(small_carried.size)] = 1.0
    return zero_line_loop(np.ascontiguousarray(lam), np.ascontiguousarray(to_y), np.ascontiguousarray(to_s), unit, s)


class _Coupling:
    """C = a_RR - S, the line-to-line block of the closed loop less every line's cyclic shift S, applied
    without forming it (at N = 2000 it is 4000 x 4000; `ClosedLoop.lines_times`)."""

    def __init__(self, loop: ClosedLoop, lines: slice, n_lines: int, n: int) -> None:
        self.loop, self.lines, self.n_lines, self.n = loop, lines, n_lines, n

    @property
    def size(self) -> int:
        return self.lines.stop - self.lines.start

    def times(self, x: np.ndarray) -> np.ndarray:
        """C x: (S x)[line tap i] = x[line tap i + 1 (mod N)]."""
        shifted = np.roll(x.reshape(self.n_lines, self.n, -1), -1, axis=1).reshape(x.shape)
        return self.loop.lines_times(self.lines, x) - shifted

    def left(self, y: np.ndarray) -> np.ndarray:
        """y C: (S^T z)[line tap i] = z[line tap i - 1 (mod N)] for z = y^T."""
        shifted = np.roll(y.T.reshape(self.n_lines, self.n, -1), 1, axis=1).reshape(y.T.shape).T
        return self.loop.lines_left(self.lines, y) - shifted


def _factor(coupling: _Coupling) -> tuple[np.ndarray, np.ndarray] | None:
    """coupling = U W with U (n x k), W (k x n) of the smallest rank that reproduces it to _FACTOR_TOL, by a
    randomised range finder with a fixed seed (deterministic; 16 columns, doubled while at most n / 4);
    None when that does not reproduce it. Reproduction is checked on 8 other random columns (an estimate of
    the Frobenius norms: E ||R x||^2 = 8 ||R||_F^2 for Gaussian x)."""
    size = coupling.size
    probe = np.random.default_rng(1).standard_normal((size, 8))
    rng = np.random.default_rng(0)
    width = min(16, size)
    while True:
        # one pass over a_RR for the range and the probe together
        ranged = coupling.times(np.hstack([rng.standard_normal((size, width)), probe]))
        seen = ranged[:, width:]
        norm = float(np.linalg.norm(seen))
        if norm == 0.0:
            return np.zeros((size, 0)), np.zeros((0, size))
        basis, _ = np.linalg.qr(ranged[:, :width])
        w = coupling.left(basis.T)
        if np.linalg.norm(seen - basis @ (w @ probe)) <= _FACTOR_TOL * norm:
            u_s, sv, w_t = np.linalg.svd(w, full_matrices=False)
            keep = sv > _RANK_TOL * sv[0]
            return basis @ (u_s[:, keep] * sv[keep]), w_t[keep]
        if 2 * width > size // 4:
            return None
        width *= 2


def _as_slice(index: np.ndarray) -> slice | np.ndarray:
    if index.size and np.array_equal(index, np.arange(index[0], index[0] + index.size)):
        return slice(int(index[0]), int(index[0]) + index.size)
    return index


def _compress_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """rows = M B with B of orthonormal rows spanning the row space (numerical rank): (M, B)."""
    qm, rm = np.linalg.qr(rows.T)
    u_s, sv, w_t = np.linalg.svd(rm, full_matrices=False)
    keep = sv > _RANK_TOL * sv[0] if sv.size and sv[0] > 0 else np.zeros(sv.size, bool)
    return (sv[keep, None] * w_t[keep]).T, (qm @ u_s[:, keep]).T

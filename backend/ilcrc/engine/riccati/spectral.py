"""The DARE of a delay-line system from its closed-loop poles: O(N^2) work and one dense solve.

Every augmented design (eqs. (25), (34) and their duals) has one N-tap delay line: A restricted to it is
the cyclic shift S (S^N = I) or its transpose, and the line meets the plant through a few states only.
Write A = S + E, with E and B nonzero on a small set Sigma of states, and let Q be q I on the line and
uncoupled from it (the paper's weights q1 I).

The stabilising solution is X = W U^-1, where the columns [u; w] span the stable deflating subspace of the
symplectic pencil
    A u = lam (u + G w),    w - Q u = lam A^T w,    G = B R^-1 B^T,
and the stable eigenvalues lam are the closed-loop poles of A - B K. On the line the resolvents have closed
forms in lam and zeta = 1 - lam^N (h = hops from tap b to tap a along the line):
    (S - lam)^-1 [a, b] = lam^(N-1-h(a,b)) / zeta,    (I - lam S^T)^-1 [a, b] = lam^h(b,a) / zeta,
so the pencil reduces to a 2|Sigma| x 2|Sigma| matrix M(lam), singular exactly at its eigenvalues
(chi(lam) = zeta^2 lam^(n-N) det M(lam) is the pencil's characteristic polynomial up to a constant).

The poles: one near each N-th root of unity w_k (Newton in zeta on the branch lam = w_k (1 - zeta)^(1/N),
which keeps zeta exact where lam^N - 1 would cancel; from afar on a coarse set of k, the others from its
interpolation), and n - N more, found together by the Aberth-Ehrlich iteration from the poles of A's
off-line block. M(lam), chi'/chi and the null vectors are compiled (`pencil`). Each eigenvector follows
from a null vector of M(lam) in O(N), so everything but the one dense solve for X is O(N^2). An answer
near the tolerance gets one Newton step in the closed loop's eigenvector basis. `dlqr` checks the DARE
residual as for any solver; `solve` also certifies the closed loop Schur from the poles, the eigenvectors'
residual and their condition (Gershgorin discs). What does not have this structure (a MIMO plant's several
lines, weights that vary along the line) returns None and goes to the SDA.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy import interpolate, linalg

from . import basis, pencil
from .dare import Attempt, defect, gain, residual
from .sparsity import nonzeros

__all__ = ["REFINE_ABOVE", "DelayLineSystem", "find_line", "find_lines", "solve"]

_MIN_TAPS = 16
"""Shorter cyclic blocks are left to the SDA (too small for the structure to pay)."""
_MAX_COUPLED = 64
"""Most coupled states (|sigma|): M(lam) is 2|sigma| square, and n - N poles are found by Aberth's method."""
_NEWTON_STEPS = 60
_COARSE = 4
_LOW = 16
"""Newton runs from afar on every _COARSE-th root of unity and the _LOW lowest frequencies (either side of
w_0); the others start from those, interpolated."""
_ROOT_TOL = 1e-12
"""Newton stops after a step below this, relative to |zeta| (the bulk) or to |lam| (the rest): its error is
then of the order of the step squared, under the rounding of chi."""
_ROUNDING_TOL = 1e-4
"""A root whose Newton steps stop shrinking above _ROOT_TOL (two close roots, where chi's rounding limits the
accuracy) is kept if its last step is below this; the DARE residual then decides."""
_REAL_TOL = 1e-10
"""A pole whose imaginary part is below this (relative) is taken as real."""
REFINE_ABOVE = 1e-12
_REFINE_STATES = 600
"""An answer whose residual is above REFINE_ABOVE (high weight ratios, a tight pair of poles: the slow 3.2
estimators, whose gains are otherwise up to 8e-9 from the SDA's) gets one Newton step in the eigenvector
basis, O(n^3) in real arithmetic (`_refined`), where a fallback to the SDA would cost far more."""
_CHUNK = 256
"""Poles whose M(lam) and null vectors are made at once (memory)."""


@dataclass(frozen=True)
class DelayLineSystem:
    """(A, B, Q, R) as a delay line plus coupling on the states `sigma` (see the module docstring)."""

    n: int
    taps: int  # N
    start: int  # the line's first state
    step: int  # S e_b = e_(b + step) along the line: -1 for the shift, +1 for its transpose
    q_line: float
    sigma: np.ndarray  # coupled states: rows and columns of E, rows of B
    on_line: np.ndarray  # which of sigma lie on the line
    e: np.ndarray  # E[sigma, sigma]
    g: np.ndarray  # G[sigma, sigma]
    q_rest: np.ndarray  # Q[sigma, sigma] off the line (zero on line rows and columns)

    @classmethod
    def of(cls, a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> DelayLineSystem | None:
        """The structure of (A, B, Q, R), or None when they do not have it."""
        n = a.shape[0]
        lines = find_lines(a)
        if len(lines) != 1:
            return None  # none, or a MIMO plant's one line per channel: not this structure, say so at once
        ((start, taps, step),) = lines
        on = np.zeros(n, bool)
        on[start : start + taps] = True
        # E = A less the line's shift, and Q's off-diagonal part, from their nonzeros (no n x n temporaries)
        row, col = np.divmod(nonzeros(a), n)
        shift = on[row] & on[col]
        e_row, e_col = row[~shift], col[~shift]
        q_row, q_col = np.divmod(nonzeros(q), n)
        off = q_row != q_col
        q_line = np.diag(q)[on]
        if np.ptp(q_line) != 0.0 or on[q_row[off]].any() or on[q_col[off]].any():
            return None
        touched = np.zeros(n, bool)
        touched[e_row] = touched[e_col] = True
        touched |= b.any(axis=1)
        sigma = np.flatnonzero(touched)
        if np.count_nonzero(~on[sigma]) != n - taps or len(sigma) > _MAX_COUPLED:
            return None  # a state outside both the line and the coupling, or a coupling too wide to pay
        on_line = on[sigma]
        rest = np.outer(~on_line, ~on_line)
        e = a[np.ix_(sigma, sigma)].copy()
        e[np.ix_(on_line, on_line)] = 0.0  # the shift's own entries between coupled taps
        b_sigma = b[sigma]
        return cls(
            n=n,
            taps=taps,
            start=start,
            step=step,
            q_line=float(q_line[0]),
            sigma=sigma,
            on_line=on_line,
            e=e,
            g=b_sigma @ np.linalg.solve(r, b_sigma.T),
            q_rest=q[np.ix_(sigma, sigma)] * rest,
        )

    def hops(self, to: np.ndarray, origin: np.ndarray) -> np.ndarray:
        """h(a, b): k with S^k e_b = e_a, for line positions a (rows) and b (columns)."""
        return (self.step * (to[:, None] - origin[None, :])) % self.taps

    @cached_property
    def coupling(self) -> pencil.Coupling:
        """What `pencil` reads of the system: fixed for it, made once."""
        on, off = np.flatnonzero(self.on_line), np.flatnonzero(~self.on_line)
        pos = self.sigma[on] - self.start
        q_off = self.q_rest[np.ix_(off, off)]
        q_e, q_g = np.zeros_like(self.e), np.zeros_like(self.g)
        q_e[off], q_g[off] = q_off @ self.e[off], q_off @ self.g[off]
        arrays = (self.e, self.g, np.ascontiguousarray(self.e.T), q_e, q_g)
        return (on, off, self.hops(pos, pos), *(np.ascontiguousarray(x, dtype=float) for x in arrays))

    def reduced(self, lam: np.ndarray, zeta: np.ndarray) -> np.ndarray:
        """M(lam) (`pencil`) for a vector of lam with zeta = 1 - lam^N: (len(lam), 2s, 2s); nan where lam or
        zeta is zero."""
        s, usable = len(self.sigma), _usable(lam, zeta)
        m = np.full((len(lam), 2 * s, 2 * s), np.nan, complex)
        m[usable] = pencil.reduced_matrix(lam[usable], zeta[usable], self.taps, self.q_line, self.coupling)
        return m

    def log_derivative(self, lam: np.ndarray, zeta: np.ndarray) -> np.ndarray:
        """chi'(lam) / chi(lam) (infinite where lam is a root to the last digit: a zero Newton step; nan where
        lam or zeta is zero)."""
        usable = _usable(lam, zeta)
        trace = np.full(len(lam), np.nan, complex)
        trace[usable] = pencil.trace_of_solve(lam[usable], zeta[usable], self.taps, self.q_line, self.coupling)
        return trace - 2 * self.taps * lam ** (self.taps - 1) / zeta + (self.n - self.taps) / lam


def _usable(lam: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    """Where the compiled M(lam) can be evaluated: numba raises on a complex division by zero, where numpy
    gives the inf or nan that the solver's checks reject."""
    return (lam != 0) & (zeta != 0)


def solve(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> Attempt:
    """(X, certified, poles) of the DARE, the poles being A - BK's eigenvalues; (None, False, None) when A is
    not a delay-line system or a step fails."""
    system = DelayLineSystem.of(a, b, q, r)
    failed = Attempt(None, False, None)
    if system is None:
        return failed
    with np.errstate(all="ignore"):
        try:
            poles = _poles(system, a)
            if poles is None:
                return failed
            found = _real_basis(system, poles)
            if found is None:
                return failed
            x, certified = _solution(a, b, q, r, system, found)
        except (np.linalg.LinAlgError, ValueError):
            return failed
    return Attempt(x, certified, poles) if x is not None else failed


def find_line(a: np.ndarray) -> tuple[int, int, int] | None:
    """(start, N, step) of the first block of A that is the cyclic shift (step -1) or its transpose (step +1)."""
    lines = find_lines(a)
    return lines[0] if lines else None


def find_lines(a: np.ndarray) -> list[tuple[int, int, int]]:
    """(start, N, step) of every diagonal block of A that is the cyclic shift or its transpose, at least
    _MIN_TAPS long: one per internal-model channel (I_c (x) A_w)."""
    lines = []
    for offset, step in ((1, -1), (-1, 1)):
        ones = np.r_[False, np.diag(a, offset) == 1.0, False]
        starts = np.flatnonzero(ones[1:] & ~ones[:-1])
        ends = np.flatnonzero(~ones[1:] & ones[:-1])
        for start, end in zip(starts, ends, strict=True):
            taps, block = end - start + 1, a[start : end + 1, start : end + 1]
            corner = block[-1, 0] if step == -1 else block[0, -1]
            if taps >= _MIN_TAPS and corner == 1.0 and np.count_nonzero(block) == taps:
                lines.append((int(start), int(taps), step))
    return lines


def _poles(system: DelayLineSystem, a: np.ndarray) -> np.ndarray | None:
    """The n stable eigenvalues of the pencil: the bulk near the roots of unity, then the rest.

    Near w_k chi has a stable root zeta_s and its reflection, close to -conj(zeta_s): about a function of
    zeta^2. Newton therefore runs in t = zeta^2 (one root, found in a few steps from far) until the steps are
    small, then in zeta (quadratic convergence to the stable root itself). It does so from afar only on a
    coarse set of k (every _COARSE-th and the _LOW lowest frequencies, where zeta varies fastest); the other
    roots start from a cubic interpolation of log zeta in k and take Newton's steps in zeta (about 4 instead
    of 13)."""
    big_n = system.taps
    roots = np.exp(2j * np.pi * np.arange(big_n) / big_n)
    k = np.arange(big_n)
    coarse = (k % _COARSE == 0) | (np.minimum(k, big_n - k) < _LOW)
    zeta = np.full(big_n, 0.5 + 0.1j)  # off the real axis: at w_0 = 1 the root may be complex
    step = np.ones(big_n, complex)
    zeta[coarse], step[coarse] = _newton(system, roots[coarse], zeta[coarse], squared=True)
    if not coarse.all():
        known = np.flatnonzero(coarse)
        around = np.r_[known - big_n, known, known + big_n]  # k is periodic: the spline sees both neighbours
        guess = interpolate.CubicSpline(around, np.tile(np.log(zeta[known]), 3))(np.flatnonzero(~coarse))
        zeta[~coarse], step[~coarse] = _newton(system, roots[~coarse], np.exp(guess), squared=False)
        again = ~(_found(step, zeta) | coarse)  # a start too far off (the reflected root): from afar after all
        if again.any():
            zeta[again], step[again] = _newton(system, roots[again], np.full(again.sum(), 0.5 + 0.1j), squared=True)
    if not np.all(_found(step, zeta)):
        return None
    bulk = roots * np.exp(np.log1p(-zeta) / big_n)
    rest = _other_poles(system, a, bulk)
    return None if rest is None else np.r_[bulk, rest]


def _newton(
    system: DelayLineSystem, roots: np.ndarray, zeta: np.ndarray, squared: bool
) -> tuple[np.ndarray, np.ndarray]:
    """(zeta, last step) of the roots near `roots` (w_k) from `zeta`, in t = zeta^2 first where `squared`."""
    big_n = system.taps
    zeta, step = zeta.copy(), np.ones(len(zeta), complex)
    active, in_t = np.ones(len(zeta), bool), np.full(len(zeta), squared)
    for _ in range(_NEWTON_STEPS):
        z, previous = zeta[active], np.abs(step[active])
        lam = roots[active] * np.exp(np.log1p(-z) / big_n)
        slope = system.log_derivative(lam, z) * (-lam / (big_n * (1 - z)))  # d log chi / d zeta
        new = np.where(in_t[active], np.sqrt(z * z - 2 * z / slope), z - 1 / slope)
        step[active], zeta[active] = z - new, new
        in_t &= ~(np.abs(step) <= 1e-2 * np.abs(zeta))
        active[active] = ~_converged(np.abs(step[active]), previous, np.abs(zeta[active]))
        if not active.any():
            break
    return zeta, step


def _found(step: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    """Which Newton iterations in zeta ended at a stable root (|lam| < 1) with a last step within _ROUNDING_TOL."""
    return (np.abs(step) <= _ROUNDING_TOL * np.abs(zeta)) & (np.abs(1 - zeta) < 1)


def _converged(step: np.ndarray, previous: np.ndarray, size: np.ndarray) -> np.ndarray:
    """Below _ROOT_TOL, or below _ROUNDING_TOL and no longer shrinking (chi's rounding reached)."""
    return (step <= _ROOT_TOL * size) | ((step <= _ROUNDING_TOL * size) & (step > 0.5 * previous))


def _other_poles(system: DelayLineSystem, a: np.ndarray, bulk: np.ndarray) -> np.ndarray | None:
    """The n - N stable poles off the bulk, all at once by the Aberth-Ehrlich iteration: Newton on chi with
    the known roots (the bulk and its reflection 1 / conj(bulk)), the other iterates and every iterate's
    reflection deflated. Started from the poles of A's off-line block, reflected into the unit disc, and kept
    there (an iterate that leaves it is replaced by its reflection)."""
    need = system.n - system.taps
    if need == 0:
        return np.zeros(0, complex)
    off = np.setdiff1d(np.arange(system.n), np.arange(system.start, system.start + system.taps))
    poles = np.linalg.eigvals(a[np.ix_(off, off)])
    z = np.where(np.abs(poles) < 1, poles, 1 / np.conj(poles))
    z = 0.95 * z * np.exp((0.02j - 0.01) * np.arange(1, need + 1))  # distinct where the poles repeat
    known = np.r_[bulk, 1 / np.conj(bulk)]
    step = np.ones_like(z)
    for _ in range(_NEWTON_STEPS):
        others = z[:, None] - z[None, :]
        np.fill_diagonal(others, np.inf)
        deflated = (
            np.sum(1 / (z[:, None] - known[None, :]), axis=1)
            + np.sum(1 / others, axis=1)
            + np.sum(1 / (z[:, None] - 1 / np.conj(z)[None, :]), axis=1)
        )
        previous = np.abs(step)
        step = 1 / (system.log_derivative(z, -np.expm1(system.taps * np.log(z))) - deflated)
        z = z - step
        z = np.where(np.abs(z) > 1, 1 / np.conj(z), z)  # a root's reflection is a root: stay in the disc
        if not np.all(np.isfinite(z)) or np.all(_converged(np.abs(step), previous, np.abs(z))):
            break
    if not (np.all(np.abs(step) <= _ROUNDING_TOL * np.abs(z)) and np.all(np.abs(z) < 1)):
        return None
    return z


@dataclass(frozen=True)
class _Basis:
    """The stable subspace in a real basis, one vector a row: Ut = U^T, Wt = W^T (n x n), the rows being the
    real poles' vectors, then the complex poles' real parts, then their imaginary parts (`basis`)."""

    ut: np.ndarray
    wt: np.ndarray
    real: np.ndarray  # the real poles
    pairs: np.ndarray  # the complex poles in the upper half plane


def _real_basis(system: DelayLineSystem, poles: np.ndarray) -> _Basis | None:
    """The real basis of the poles' eigenvectors; None when the poles are not closed under conjugation."""
    tol = _REAL_TOL * np.abs(poles)
    real, upper = np.abs(poles.imag) <= tol, poles.imag > tol
    n_real, n_pairs = int(np.count_nonzero(real)), int(np.count_nonzero(upper))
    if n_pairs != np.count_nonzero(poles.imag < -tol) or n_real + 2 * n_pairs != system.n:
        return None
    rows = np.full((len(poles), 2), -1)
    rows[real, 0] = np.arange(n_real)
    rows[upper, 0] = n_real + np.arange(n_pairs)
    rows[upper, 1] = n_real + n_pairs + np.arange(n_pairs)
    keep = rows[:, 0] >= 0
    lam, rows = poles[keep], rows[keep]
    log_lam = np.log(lam)
    zeta = -np.expm1(system.taps * log_lam)
    null = np.concatenate(
        [
            pencil.null_vectors(system.reduced(lam[i : i + _CHUNK], zeta[i : i + _CHUNK]))
            for i in range(0, len(lam), _CHUNK)
        ]
    )
    ut, wt = basis.real_basis(
        lam,
        log_lam,
        zeta,
        null,
        rows,
        system.taps,
        system.start,
        system.step,
        system.q_line,
        system.sigma,
        system.on_line,
        np.ascontiguousarray(system.e),
        np.ascontiguousarray(system.g),
        np.ascontiguousarray(system.q_rest),
        system.n,
    )
    return _Basis(ut, wt, poles[real], poles[upper])


def _solution(
    a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, system: DelayLineSystem, found: _Basis
) -> tuple[np.ndarray, bool]:
    """X = W U^-1 in the real basis (refined where it misses the tolerance), and whether A - B K is certified
    Schur."""
    lu = linalg.lu_factor(found.ut, check_finite=False)
    x = linalg.lu_solve(lu, found.wt, check_finite=False).T
    x += x.T
    x *= 0.5
    if a.shape[0] <= _REFINE_STATES:
        before = residual(a, b, q, r, x)
        if before > REFINE_ABOVE:
            x = _refined(a, b, q, r, x, before, lu, found)
    return x, _certified(a, b, r, x, system, lu, found)


def _certified(
    a: np.ndarray,
    b: np.ndarray,
    r: np.ndarray,
    x: np.ndarray,
    system: DelayLineSystem,
    lu: tuple[np.ndarray, np.ndarray],
    found: _Basis,
) -> bool:
    """Whether A - BK is certified Schur. With F = (A - BK) U - U diag(poles), A - BK is similar to
    diag(poles) + U^-1 F, whose eigenvalues lie in the union of Gershgorin discs about the poles with radii
    the column sums of |U^-1 F|. First these are bounded by ||U^-1||_1 ||f_j||_1 (the real basis has the same
    inverse norm, up to its 2 x 2 blocks' factor 1): dgecon estimates ||U_real^-1||_1 = ||U_real^-T||_inf from
    the factors already made, and 10 covers the estimate. For the poles where that bound is too wide (a slow
    one within ~1e-5 of the circle at N = 2000), their columns of U^-1 F themselves are made with the same
    factors (a solve with a few right-hand sides, where `dlqr` would otherwise do an eig of A - BK), twice
    their sums covering the solve's rounding."""
    ut, n_real, n_pairs = found.ut, len(found.real), len(found.pairs)
    misfit = _misfit(a, b, r, x, system, found)
    sizes = np.abs(misfit[:n_real]).sum(axis=1)
    pair_sizes = np.hypot(misfit[n_real : n_real + n_pairs], misfit[n_real + n_pairs :]).sum(axis=1)
    moduli = np.abs(np.r_[found.real, found.pairs, found.pairs])
    u_norm = float(np.abs(ut).sum(axis=1).max())
    rcond = linalg.lapack.dgecon(lu[0], u_norm, norm="I")[0]
    if not rcond > 0:
        return False
    wide = moduli + 10 * np.r_[sizes, pair_sizes, pair_sizes] / (rcond * u_norm) >= 1.0
    reals, pairs = np.flatnonzero(wide[:n_real]), np.flatnonzero(wide[n_real : n_real + n_pairs])
    if len(reals) + len(pairs) == 0:
        return True
    columns = np.r_[reals, n_real + pairs, n_real + n_pairs + pairs]
    e_real = linalg.lu_solve(lu, misfit[columns].T, trans=1, check_finite=False)  # U_real^-1 F_real (Ut = U_real^T)
    part, first, second = np.split(e_real, [len(reals), len(reals) + len(pairs)], axis=1)
    e = _rows_to_pairs(np.hstack([part, first + 1j * second, first - 1j * second]), n_real, n_pairs)  # T^-1 (.) T
    return bool(np.all(moduli[columns] + 2 * np.abs(e).sum(axis=0) < 1.0))


def _misfit(
    a: np.ndarray, b: np.ndarray, r: np.ndarray, x: np.ndarray, system: DelayLineSystem, found: _Basis
) -> np.ndarray:
    """F_real^T = Ut (A - BK)^T - Lambda_real^T Ut, a row per basis vector: (A - BK) U is the line's shift (a roll
    of the line's columns of Ut), the coupling on sigma and the rank-p B K; a complex pair a + i b with pole
    alpha + i beta has (A - BK) a = alpha a - beta b and (A - BK) b = beta a + alpha b."""
    ut, n_real, n_pairs = found.ut, len(found.real), len(found.pairs)
    line, sigma, taps = slice(system.start, system.start + system.taps), system.sigma, system.taps
    out = np.zeros_like(ut)
    # the line's columns rolled by `step`, copied in two slices (np.roll would make an n x N temporary)
    shift, rolled, source = system.step % taps, out[:, line], ut[:, line]
    rolled[:, shift:], rolled[:, :shift] = source[:, : taps - shift], source[:, taps - shift :]
    out[:, sigma] += ut[:, sigma] @ system.e.T
    reached = np.flatnonzero(b.any(axis=1))  # B K only writes the rows of B that are not zero
    out[:, reached] -= (ut @ gain(a, b, r, x).T) @ b[reached].T
    re, im = slice(n_real, n_real + n_pairs), slice(n_real + n_pairs, system.n)
    alpha, beta = found.pairs.real[:, None], found.pairs.imag[:, None]
    out[:n_real] -= found.real.real[:, None] * ut[:n_real]
    out[re] -= alpha * ut[re] - beta * ut[im]
    out[im] -= beta * ut[re] + alpha * ut[im]
    return out


def _refined(
    a: np.ndarray,
    b: np.ndarray,
    q: np.ndarray,
    r: np.ndarray,
    x: np.ndarray,
    before: float,
    lu: tuple[np.ndarray, np.ndarray],
    found: _Basis,
) -> np.ndarray:
    """One Newton (Kleinman) step X + D, D - Ac^T D Ac = defect(X), Ac = A - BK, solved in Ac's eigenvector basis
    in real arithmetic; kept if it lowers the residual `before`.

    With U the complex eigenvectors (Ac U = U diag(lam)) and U_r = Ut^T the real basis, U = U_r T (T: a real
    pole's column as it is, a complex pair's u = a + i b and its conjugate a - i b). D = U^-T Y U^-1 with
    Y_ij = (U^T defect U)_ij / (1 - lam_i lam_j), i.e. D = U_r^-T Z U_r^-1 with Z = T^-T Y T^-1 real: the
    O(n^3) work is real (U_r^T defect U_r and two solves with Ut's factors), T only costs O(n^2)."""
    ut, n_real, n_pairs = found.ut, len(found.real), len(found.pairs)
    c = ut @ defect(a, b, q, r, x) @ ut.T
    lam = np.r_[found.real, found.pairs, found.pairs.conj()]
    y = _pairs(_pairs(c, n_real, n_pairs, inverse=False).T, n_real, n_pairs, inverse=False).T
    y /= 1 - lam[:, None] * lam[None, :]
    z = _pairs(_pairs(y, n_real, n_pairs, inverse=True).T, n_real, n_pairs, inverse=True).T.real
    step = linalg.lu_solve(lu, linalg.lu_solve(lu, z).T).T  # Ut = U_r^T: U_r^-T Z U_r^-1
    better = x + 0.5 * (step + step.T)
    return better if residual(a, b, q, r, better) < before else x


def _rows_to_pairs(m: np.ndarray, n_real: int, n_pairs: int) -> np.ndarray:
    """T^-1 m: rows [real, a, b] to [real, (a - i b) / 2, (a + i b) / 2] (`_pairs`' T, applied from the left)."""
    real, first, second = m[:n_real], m[n_real : n_real + n_pairs], m[n_real + n_pairs :]
    return np.vstack([real, 0.5 * (first - 1j * second), 0.5 * (first + 1j * second)])


def _pairs(m: np.ndarray, n_real: int, n_pairs: int, *, inverse: bool) -> np.ndarray:
    """m T (columns [real, a, b] to [real, a + i b, a - i b]), or m T^-1 (back: a = (u + u')/2, b = (u - u')/(2i))."""
    real, first, second = m[:, :n_real], m[:, n_real : n_real + n_pairs], m[:, n_real + n_pairs :]
    if inverse:
        return np.hstack([real, 0.5 * (first + second), -0.5j * (first - second)])
    return np.hstack([real, first + 1j * second, first - 1j * second])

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
from scipy import interpolate, linalg, sparse

from . import pencil
from .dare import Attempt, defect, gain, residual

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
basis, O(n^3) in complex arithmetic: up to about 0.2 s at _REFINE_STATES states, where a fallback to the
SDA would cost far more."""
_CHUNK = 256
"""Poles whose eigenvectors are assembled at once (bounds memory to _CHUNK x 2N complex numbers)."""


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
        e = a.copy()
        e[start : start + taps, start : start + taps] = 0.0
        q_line = np.diag(q)[on]
        q_off = q - np.diag(np.diag(q))
        if np.ptp(q_line) != 0.0 or q_off[on].any() or q_off[:, on].any():
            return None
        sigma = np.flatnonzero(e.any(axis=1) | e.any(axis=0) | b.any(axis=1))
        if np.count_nonzero(~on[sigma]) != n - taps or len(sigma) > _MAX_COUPLED:
            return None  # a state outside both the line and the coupling, or a coupling too wide to pay
        on_line = on[sigma]
        rest = np.outer(~on_line, ~on_line)
        g = b @ np.linalg.solve(r, b.T)
        return cls(
            n=n,
            taps=taps,
            start=start,
            step=step,
            q_line=float(q_line[0]),
            sigma=sigma,
            on_line=on_line,
            e=e[np.ix_(sigma, sigma)],
            g=g[np.ix_(sigma, sigma)],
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
            u, w = _eigenvectors(system, poles)
            x, certified = _solution(a, b, q, r, poles, u, w)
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


def _eigenvectors(system: DelayLineSystem, poles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Columns u, w (n x n complex) of the pencil's eigenvectors, each u of unit norm."""
    u = np.empty((len(poles), system.n), complex)  # a row per pole while assembling
    w = np.empty_like(u)
    for chunk in range(0, len(poles), _CHUNK):
        rows = slice(chunk, chunk + _CHUNK)
        u[rows], w[rows] = _eigenvector_rows(system, poles[rows])
    scale = 1 / np.linalg.norm(u, axis=1, keepdims=True)
    return (u * scale).T, (w * scale).T


def _eigenvector_rows(system: DelayLineSystem, lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    big_n, s = system.taps, len(system.sigma)
    zeta = -np.expm1(big_n * np.log(lam))
    z = pencil.null_vectors(system.reduced(lam, zeta))  # [u_sigma; w_sigma]
    u_sig, w_sig = z[:, :s], z[:, s:]
    y = lam[:, None] * (w_sig @ system.g.T) - u_sig @ system.e.T  # (S - lam) u = y on sigma
    v = w_sig @ system.e  # E^T w on sigma
    # On the line u = P1 y and w = P2 y + lam P3 E^T w, with the closed forms of `pencil`.
    u, w = np.zeros((len(lam), system.n), complex), np.zeros((len(lam), system.n), complex)
    powers = _powers(lam, 2 * big_n)
    y_zeta, v_zeta = y / zeta[:, None], lam[:, None] * v / zeta[:, None]
    taps, line = np.arange(big_n), slice(system.start, system.start + big_n)
    for j in np.flatnonzero(system.on_line):
        h_ab = system.hops(taps, np.array([system.sigma[j] - system.start]))[:, 0]
        h_ba = (-h_ab) % big_n
        kernel = (big_n - h_ba) * powers[:, big_n - 1 + h_ba] + h_ba * powers[:, np.maximum(h_ba - 1, 0)]
        u[:, line] += powers[:, big_n - 1 - h_ab] * y_zeta[:, j : j + 1]
        w[:, line] += (
            system.q_line * kernel * (y_zeta[:, j : j + 1] / zeta[:, None]) + powers[:, h_ba] * v_zeta[:, j : j + 1]
        )
    rest = np.flatnonzero(~system.on_line)
    u[:, system.sigma[rest]] = -y[:, rest] / lam[:, None]
    w[:, system.sigma[rest]] = -(y @ system.q_rest.T)[:, rest] / lam[:, None] + lam[:, None] * v[:, rest]
    return u, w


def _powers(lam: np.ndarray, count: int, block: int = 64) -> np.ndarray:
    """lam^e for e = 0 .. count - 1, (len(lam), count): lam^(block i) lam^j, two short tables of exp."""
    log_lam = np.log(lam)[:, None]
    low = np.exp(log_lam * np.arange(block))
    high = np.exp(log_lam * (block * np.arange(-(-count // block))))
    return (high[:, :, None] * low[:, None, :]).reshape(len(lam), -1)[:, :count]


def _solution(
    a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, poles: np.ndarray, u: np.ndarray, w: np.ndarray
) -> tuple[np.ndarray | None, bool]:
    """X = W U^-1 in a real basis of the subspace (refined where it misses the tolerance), and whether
    A - B K is certified Schur."""
    upper = poles.imag > _REAL_TOL * np.abs(poles)
    real = np.abs(poles.imag) <= _REAL_TOL * np.abs(poles)
    if np.count_nonzero(upper) != np.count_nonzero(poles.imag < -_REAL_TOL * np.abs(poles)):
        return None, False
    phase = u[np.argmax(np.abs(u), axis=0), np.arange(u.shape[1])]
    phase = np.where(real, phase / np.abs(phase), 1.0)
    u, w = u / phase, w / phase
    u_real = np.hstack([u[:, real].real, u[:, upper].real, u[:, upper].imag])
    w_real = np.hstack([w[:, real].real, w[:, upper].real, w[:, upper].imag])
    if u_real.shape[1] != a.shape[0]:
        return None, False
    lu = linalg.lu_factor(u_real.T)
    x = linalg.lu_solve(lu, w_real.T).T
    x = 0.5 * (x + x.T)
    if a.shape[0] <= _REFINE_STATES:
        before = residual(a, b, q, r, x)
        if before > REFINE_ABOVE:
            x = _refined(a, b, q, r, x, before, poles, u)
    # Certificate: with F = (A - BK) U - U diag(poles), A - BK is similar to diag(poles) + U^-1 F, whose
    # eigenvalues lie in the union of Gershgorin discs about the poles with radii ||U^-1 f_j||_1 <=
    # ||U^-1||_1 ||f_j||_1 (the real basis has the same inverse norm, up to its 2 x 2 blocks' factor 1).
    # dgecon estimates ||U_real^-1||_1 = ||U_real^-T||_inf from the factors already made; 10 covers the estimate.
    misfit = sparse.csr_matrix(a) @ u - b @ (gain(a, b, r, x) @ u) - u * poles
    u_norm = float(np.abs(u_real).sum(axis=0).max())
    rcond = linalg.lapack.dgecon(lu[0], u_norm, norm="I")[0]
    radii = 10 * np.abs(misfit).sum(axis=0) / (rcond * u_norm) if rcond > 0 else np.inf
    return x, bool(np.all(np.abs(poles) + radii < 1.0))


def _refined(
    a: np.ndarray,
    b: np.ndarray,
    q: np.ndarray,
    r: np.ndarray,
    x: np.ndarray,
    before: float,
    poles: np.ndarray,
    u: np.ndarray,
) -> np.ndarray:
    """One Newton (Kleinman) step X + D, D - Ac^T D Ac = defect(X), Ac = A - BK, solved in Ac's eigenvector basis
    U (D = U^-T Y U^-1, Y_ij = (U^T defect U)_ij / (1 - lam_i lam_j)); kept if it lowers the residual `before`."""
    y = (u.T @ defect(a, b, q, r, x) @ u) / (1 - poles[:, None] * poles[None, :])
    factors = linalg.lu_factor(u.T)
    step = linalg.lu_solve(factors, linalg.lu_solve(factors, y).T).T.real
    better = x + 0.5 * (step + step.T)
    return better if residual(a, b, q, r, better) < before else x

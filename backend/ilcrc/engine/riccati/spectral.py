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
which keeps zeta exact where lam^N - 1 would cancel), and n - N more, found together by the Aberth-Ehrlich
iteration from the poles of A's off-line block. Each eigenvector follows from a null vector of M(lam) in
O(N), so everything but the one dense solve for X is O(N^2). An answer near the tolerance gets one Newton
step in the closed loop's eigenvector basis. `dlqr` checks the DARE residual as for any solver; `solve`
also certifies the closed loop Schur from the poles, the eigenvectors' residual and their condition
(Gershgorin discs). What does not have this structure (a MIMO plant's several lines, weights that vary along
the line) returns None and goes to the SDA.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy import linalg, sparse

from .dare import Attempt, defect, gain, residual

__all__ = ["REFINE_ABOVE", "DelayLineSystem", "find_line", "solve"]

_MIN_TAPS = 16
"""Shorter cyclic blocks are left to the SDA (too small for the structure to pay)."""
_MAX_COUPLED = 64
"""Most coupled states (|sigma|): M(lam) is 2|sigma| square, and n - N poles are found by Aberth's method."""
_NEWTON_STEPS = 60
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
        line = find_line(a)
        if line is None:
            return None
        start, taps, step = line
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
    def _parts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(positions in sigma on the line, off it, Q off the line, h(a, b) between the coupled taps): fixed
        for the system, read by every evaluation of M."""
        on, off = np.flatnonzero(self.on_line), np.flatnonzero(~self.on_line)
        pos = self.sigma[on] - self.start
        return on, off, self.q_rest[np.ix_(off, off)], self.hops(pos, pos)

    def reduced(self, lam: np.ndarray, zeta: np.ndarray, derivative: bool = False) -> tuple[np.ndarray, ...]:
        """M(lam) = I - Phi(lam) (and dM/dlam) for a vector of lam with zeta = 1 - lam^N, each
        (len(lam), 2s, 2s): with P1 = (S - lam)^-1, P2 = (I - lam S^T)^-1 Q (S - lam)^-1 and
        P3 = (I - lam S^T)^-1 on sigma, Phi = [[-P1 E, lam P1 G], [-P2 E, lam (P2 G + P3 E^T)]].
        Off the line P1 = -I / lam, P2 = -Q / lam, P3 = I."""
        values, slopes = self._line_resolvents(lam, zeta)
        lam3 = lam[:, None, None]
        inverse = 1 / lam3
        s = len(self.sigma)
        left, right = self._columns(values, (-inverse, -inverse, 1.0))
        m = np.empty((len(lam), 2 * s, 2 * s), complex)
        m[:, :, :s], m[:, :, s:] = -left, -lam3 * right
        m[:, np.arange(2 * s), np.arange(2 * s)] += 1.0
        if not derivative:
            return (m,)
        d_left, d_right = self._columns(slopes, (inverse**2, inverse**2, 0.0))
        dm = np.empty_like(m)
        dm[:, :, :s], dm[:, :, s:] = -d_left, -(lam3 * d_right + right)  # the product rule on lam (...)
        return m, dm

    def _columns(
        self, line: tuple[np.ndarray, ...], rest: tuple[np.ndarray | float, ...]
    ) -> tuple[np.ndarray, np.ndarray]:
        """Phi's two block columns without the factor lam of the second, [-P1 E; -P2 E] and [P1 G; P2 G + P3 E^T],
        from P1, P2, P3 given by their line blocks and, off the line, c1 I, c2 Q, c3 I."""
        s = len(self.sigma)
        on, off, q_off, _ = self._parts
        count = len(line[0])

        def times(which: int, y: np.ndarray) -> np.ndarray:  # P_which @ y
            out = np.empty((count, s, y.shape[1]), complex)
            out[:, on] = line[which] @ y[on]
            out[:, off] = rest[which] * (q_off @ y[off] if which == 1 else y[off])
            return out

        e, g = self.e, self.g
        left, right = np.empty((count, 2 * s, s), complex), np.empty((count, 2 * s, s), complex)
        left[:, :s], left[:, s:] = -times(0, e), -times(1, e)
        right[:, :s], right[:, s:] = times(0, g), times(1, g) + times(2, e.T)
        return left, right

    def _line_resolvents(
        self, lam: np.ndarray, zeta: np.ndarray
    ) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
        """(P1, P2, P3) on the line's coupled taps and their derivatives in lam. With h = h(a, b), h' = h(b, a):
        P1 = lam^(N-1-h) / zeta, P3 = lam^h' / zeta, P2 = q ((N - h') lam^(N-1+h') + h' lam^(h'-1)) / zeta^2
        (the sum over the line of the two closed forms)."""
        big_n = self.taps
        h_ab = self._parts[3]
        h_ba = h_ab.T
        lam3, zeta3 = lam[:, None, None], zeta[:, None, None]
        log_lam = np.log(lam3)

        def power(k: np.ndarray | int) -> np.ndarray:
            return np.exp(k * log_lam)

        grow = big_n * power(big_n - 1) / zeta3  # d(1/zeta)/dlam = grow / zeta

        def over_zeta(k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            f = power(k) / zeta3
            return f, k * power(k - 1) / zeta3 + grow * f

        kernel = (big_n - h_ba) * power(big_n - 1 + h_ba) + h_ba * power(h_ba - 1)
        dkernel = (big_n - h_ba) * (big_n - 1 + h_ba) * power(big_n - 2 + h_ba) + h_ba * (h_ba - 1) * power(h_ba - 2)
        p1, p3 = over_zeta(big_n - 1 - h_ab), over_zeta(h_ba)
        p2 = (self.q_line * kernel / zeta3**2, self.q_line * (dkernel + 2 * grow * kernel) / zeta3**2)
        return (p1[0], p2[0], p3[0]), (p1[1], p2[1], p3[1])

    def log_derivative(self, lam: np.ndarray, zeta: np.ndarray) -> np.ndarray:
        """chi'(lam) / chi(lam)."""
        m, dm = self.reduced(lam, zeta, derivative=True)
        try:
            trace = np.trace(np.linalg.solve(m, dm), axis1=1, axis2=2)
        except np.linalg.LinAlgError:  # some lam is a root to the last digit: an infinite slope, a zero step
            trace = np.array([_trace_of_solve(one, slope) for one, slope in zip(m, dm, strict=True)])
        return trace - 2 * self.taps * lam ** (self.taps - 1) / zeta + (self.n - self.taps) / lam


def _trace_of_solve(m: np.ndarray, dm: np.ndarray) -> complex:
    try:
        return complex(np.trace(np.linalg.solve(m, dm)))
    except np.linalg.LinAlgError:
        return complex(np.inf)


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
    """(start, N, step) of a block of A that is the cyclic shift (step -1) or its transpose (step +1)."""
    for offset, step in ((1, -1), (-1, 1)):
        ones = np.r_[False, np.diag(a, offset) == 1.0, False]
        starts = np.flatnonzero(ones[1:] & ~ones[:-1])
        ends = np.flatnonzero(~ones[1:] & ones[:-1])
        for start, end in zip(starts, ends, strict=True):
            taps, block = end - start + 1, a[start : end + 1, start : end + 1]
            corner = block[-1, 0] if step == -1 else block[0, -1]
            if taps >= _MIN_TAPS and corner == 1.0 and np.count_nonzero(block) == taps:
                return int(start), int(taps), step
    return None


def _poles(system: DelayLineSystem, a: np.ndarray) -> np.ndarray | None:
    """The n stable eigenvalues of the pencil: the bulk near the roots of unity, then the rest.

    Near w_k chi has a stable root zeta_s and its reflection, close to -conj(zeta_s): about a function of
    zeta^2. Newton therefore runs in t = zeta^2 (one root, found in a few steps from far) until the steps are
    small, then in zeta (quadratic convergence to the stable root itself)."""
    big_n = system.taps
    roots = np.exp(2j * np.pi * np.arange(big_n) / big_n)
    zeta = np.full(big_n, 0.5 + 0.1j)  # off the real axis: at w_0 = 1 the root may be complex
    step = np.ones(big_n, complex)
    active, squared = np.ones(big_n, bool), np.ones(big_n, bool)
    for _ in range(_NEWTON_STEPS):
        z, previous = zeta[active], np.abs(step)
        lam = roots[active] * np.exp(np.log1p(-z) / big_n)
        slope = system.log_derivative(lam, z) * (-lam / (big_n * (1 - z)))  # d log chi / d zeta
        new = np.where(squared[active], np.sqrt(z * z - 2 * z / slope), z - 1 / slope)
        step[active], zeta[active] = z - new, new
        squared &= ~(np.abs(step) <= 1e-2 * np.abs(zeta))
        active &= ~_converged(np.abs(step), previous, np.abs(zeta))
        if not active.any():
            break
    if not (np.all(np.abs(step) <= _ROUNDING_TOL * np.abs(zeta)) and np.all(np.abs(1 - zeta) < 1)):
        return None
    bulk = roots * np.exp(np.log1p(-zeta) / big_n)
    rest = _other_poles(system, a, bulk)
    return None if rest is None else np.r_[bulk, rest]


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
    m = system.reduced(lam, zeta)[0]
    # The null vector [u_sigma; w_sigma], found again by SVD with w scaled to u's size: w = X u is far larger
    # than u where X is (slow modes), and an unbalanced null vector loses u's digits.
    z = np.linalg.solve(m, np.ones((len(lam), 2 * s, 1)))[..., 0]  # inverse iteration: enough for the sizes
    size = np.ones((len(lam), 2 * s))
    size[:, s:] = (np.linalg.norm(z[:, s:], axis=1) / np.linalg.norm(z[:, :s], axis=1))[:, None]
    z = np.conj(np.linalg.svd(m * size[:, None, :] / size[:, :, None])[2][:, -1, :]) * size
    u_sig, w_sig = z[:, :s], z[:, s:]
    y = lam[:, None] * (w_sig @ system.g.T) - u_sig @ system.e.T  # (S - lam) u = y on sigma
    v = w_sig @ system.e  # E^T w on sigma
    # On the line u = P1 y and w = P2 y + lam P3 E^T w, with the closed forms of `_line_resolvents`.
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

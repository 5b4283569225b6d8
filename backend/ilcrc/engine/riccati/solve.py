"""`dlqr`: the stabilising DARE solution and LQR gain, by the first method whose answer checks out.

X = A^T X A - A^T X B (R + B^T X B)^-1 B^T X A + Q, K = (R + B^T X B)^-1 B^T X A, A - B K Schur.

The methods (`METHODS`) are tried in turn: the closed-loop poles of a delay-line system (`spectral`, O(N^2)
and one dense solve), then the SDA with its early doublings kept sparse + low rank (`structured`), then the
dense SDA (`doubling`); `scipy.linalg.solve_discrete_are` is the last resort. The relative residual is always
checked and a bad answer raises.

Solutions are remembered (`solutions`): a user tuning q1, q2, r re-solves only the state-feedback equation,
while the estimator's, which those weights do not touch, is reused.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import linalg

from ..errors import EngineError
from . import doubling, solutions, spectral, structured
from .dare import Attempt, gain, residual
from .limits import RESIDUAL_TOL
from .sparsity import sparse_positions

__all__ = ["METHODS", "LqrSolution", "Method", "RiccatiError", "Solver", "dlqr", "scipy_dlqr"]


class RiccatiError(EngineError):
    """No stabilising DARE solution could be found (pair not stabilisable or not detectable), or the arguments do
    not make a DARE; `field` names the argument ("a", "b", "q", "r") where one is at fault, else it is empty."""

    def __init__(self, message: str, field: str = "") -> None:
        super().__init__(field, message)

    def __reduce__(self) -> tuple[type[RiccatiError], tuple[str, str]]:
        return (type(self), (self.message, self.field))


@dataclass(frozen=True)
class LqrSolution:
    """Gain k (p x n), DARE solution x (n x n), its relative residual, the method used, and the closed loop's
    eigenvalues where the method found them (`spectral`; None otherwise)."""

    k: np.ndarray
    x: np.ndarray
    residual: float
    solver: str
    poles: np.ndarray | None = None


Solver = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], LqrSolution]
"""What a design calls for each Riccati equation: `dlqr`, or `scipy_dlqr` for the benchmark's baseline."""


@dataclass(frozen=True)
class Method:
    """A named way to solve the DARE; it returns no X for a system without its structure."""

    name: str
    solve: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], Attempt]


METHODS: tuple[Method, ...] = (
    Method("spectral", spectral.solve),
    Method("sda-structured", structured.solve),
    Method("sda", doubling.solve),
)
"""Tried in turn until one's answer has a residual within RESIDUAL_TOL."""


def dlqr(
    a: ArrayLike, b: ArrayLike, q: ArrayLike, r: ArrayLike, *, methods: tuple[Method, ...] = METHODS
) -> LqrSolution:
    """Stabilising LQR gain K = (R + B^T X B)^-1 B^T X A of the DARE solution X (X read-only).

    a : (n, n), b : (n, p), q : (n, n) symmetric PSD, r : (p, p) symmetric PSD. `methods` are tried in turn
    (a remembered solution is used whichever they are: `solutions.forget()` first to time or test one); they
    all need R^-1, so a singular R goes to scipy's extended pencil, which needs only R + B^T X B invertible
    (`_usable`).
    Raises RiccatiError naming the argument when the arguments are not a DARE (shapes, non-finite entries,
    asymmetric Q or R, R not PSD), and when no method returns a stabilising solution within RESIDUAL_TOL.
    """
    a, b, q, r = _validated(a, b, q, r)
    name = solutions.key(a, b, q, r)
    known = solutions.load(name)
    if known is not None and known["x"].shape == a.shape:
        x, res = known["x"], _checked(a, b, q, r, known["x"])[0]
        if res <= RESIDUAL_TOL:  # checked like a fresh answer: it may have come from a file
            poles = known.get("poles")
            return LqrSolution(k=_gain(a, b, r, x), x=x, residual=res, solver=str(known["solver"]), poles=poles)
    solution = _solve(a, b, q, r, _usable(methods, b, q, r))
    fields = {"x": solution.x, "solver": np.array(solution.solver)}
    solutions.save(name, fields if solution.poles is None else fields | {"poles": solution.poles})
    return solution


def scipy_dlqr(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> LqrSolution:
    """`scipy.linalg.solve_discrete_are` plus the gain, its answer taken as it is (no residual, no Schur
    check, nothing remembered: what a user of scipy would do): the baseline of the engine benchmark, timed
    through the same design code (`design(..., solver=scipy_dlqr)`)."""
    x = _scipy(a, b, q, r)
    x = 0.5 * (x + x.T)
    return LqrSolution(k=gain(a, b, r, x), x=x, residual=np.nan, solver="scipy")


def _solve(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, methods: tuple[Method, ...]) -> LqrSolution:
    """The first method's answer within RESIDUAL_TOL, else scipy's, if bounded (`_bounded`); the closed loop checked
    by eig unless the method certified it Schur."""
    x, certified, poles, solver, res = None, False, None, "scipy", np.inf
    for method in methods:
        try:
            x, certified, poles = method.solve(a, b, q, r)
        except np.linalg.LinAlgError:  # a method that breaks down (a singular step) has no answer
            x, certified, poles = None, False, None
        res, x = _checked(a, b, q, r, x)
        if res <= RESIDUAL_TOL:
            solver = method.name
            break
    if x is None or not res <= RESIDUAL_TOL:  # (no x means an infinite residual)
        certified, poles = False, None
        res, x = _checked(a, b, q, r, _scipy(a, b, q, r))
    if x is None or not (np.isfinite(res) and res <= RESIDUAL_TOL):
        raise RiccatiError(f"Riccati residual {res:.2e} exceeds {RESIDUAL_TOL:.0e}")
    _bounded(a, b, q, r, x)
    k = _gain(a, b, r, x)
    if not certified:
        radius = float(np.max(np.abs(np.linalg.eigvals(a - b @ k))))
        if not radius < 1.0:
            raise RiccatiError(f"LQR closed loop is not Schur (spectral radius {radius:.12f})")
    return LqrSolution(k=k, x=x, residual=res, solver=solver, poles=poles)


def _bounded(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, x: np.ndarray) -> None:
    """RiccatiError when eps ||X|| exceeds the size the data give X, max(||Q||, ||R|| max(1, ||A||)^2 / ||B||^2)
    (Frobenius norms; the second is X's size for Q = 0 and an unstable A): Q and R are then below X's rounding,
    and so are the residual (relative to ||X||), any Schur certificate and eig of A - BK. An undetectable (or
    unstabilisable) mode on the unit circle does this: the doublings' H grows until rounding stops it
    (||X|| = 4.6e30 on the estimator of z(z - 1)/(z - 1)^2 with an internal model, where eig of A - BK gave
    0.9999998 and of its transpose 1.00008)."""
    reach = float(np.linalg.norm(b)) ** 2
    if reach == 0.0:  # (or below the range of floats) X solves a Lyapunov equation in Q alone
        return
    scale = max(float(np.linalg.norm(q)), float(np.linalg.norm(r)) * max(1.0, float(np.linalg.norm(a))) ** 2 / reach)
    size = float(np.linalg.norm(x))
    if size * np.finfo(float).eps > scale:
        raise RiccatiError(
            f"the solution grew to ||X|| = {size:.1e}, beyond what Q and R (size {scale:.1e}) carry in double "
            "precision: a mode on the unit circle that Q does not see or B does not reach"
        )


def _validated(a: ArrayLike, b: ArrayLike, q: ArrayLike, r: ArrayLike) -> tuple[np.ndarray, ...]:
    """The arguments as float arrays (the same objects when they are float arrays already) if they make a DARE:
    real 2-D arrays of matching shapes, finite, Q and R symmetric (to scipy's tolerance: ||M - M^T||_1 within
    100 spacings of ||M||_1), R positive semidefinite; RiccatiError naming the first argument that is not,
    expected against got."""
    arrays = {}
    for name, value in {"a": a, "b": b, "q": q, "r": r}.items():
        array = np.asarray(value)
        if array.ndim != 2 or not np.issubdtype(array.dtype, np.number) or np.iscomplexobj(array):
            got = f"{array.dtype} of shape {array.shape}"
            raise RiccatiError(f"{name.upper()} must be a real 2-D array, got {got}", name)
        arrays[name] = array.astype(float, copy=False)
        if not np.all(np.isfinite(arrays[name])):
            raise RiccatiError(f"{name.upper()} has non-finite entries", name)
    n, p = arrays["b"].shape
    for name, shape in (("a", (n, n)), ("q", (n, n)), ("r", (p, p))):
        if arrays[name].shape != shape:
            expected = f"{shape} for B of shape {(n, p)}"
            raise RiccatiError(f"{name.upper()} must be {expected}, got {arrays[name].shape}", name)
    for name in ("q", "r"):
        mat = arrays[name]
        if not _mirrored(mat) and np.linalg.norm(mat - mat.T, 1) > 100 * np.spacing(np.linalg.norm(mat, 1)):
            raise RiccatiError(f"{name.upper()} must be symmetric", name)
    smallest = float(np.min(np.linalg.eigvalsh(arrays["r"]), initial=0.0))
    if smallest < -100 * np.spacing(np.linalg.norm(arrays["r"], 2)):
        raise RiccatiError(f"R must be positive semidefinite; its smallest eigenvalue is {smallest:.3g}", "r")
    return arrays["a"], arrays["b"], arrays["q"], arrays["r"]


def _mirrored(mat: np.ndarray) -> bool:
    """Whether a square matrix is exactly symmetric, judged from its nonzeros when it is mostly zeros (the
    augmented Q: 5 ms at N = 2000 where mat - mat.T takes 25); False only says "not shown symmetric"."""
    found = sparse_positions(mat)
    if found is None:
        return False
    where, rows, cols = found
    flat = mat.reshape(-1)
    return bool(np.array_equal(flat[cols * mat.shape[1] + rows], flat[where]))


def _usable(methods: tuple[Method, ...], b: np.ndarray, q: np.ndarray, r: np.ndarray) -> tuple[Method, ...]:
    """The methods that can take this R: all of them need R^-1, so none for an R that is not positive definite in
    floating point (no Cholesky factor, or a condition number beyond 1/eps: a rank-one R may factor on a pivot of
    rounding); and for an R below the rounding of B^T Q B (so of R + B^T X B, as X >= Q) only the spectral one,
    whose Schur certificate comes from the poles: the doublings' G = B R^-1 B^T is then so large that A_k vanishes
    after one step whatever the closed loop (R = 1e-286 on a mode at z = 1 gave a certified |z| = 1.39)."""
    try:
        np.linalg.cholesky(r)
    except np.linalg.LinAlgError:
        return ()
    if not np.linalg.cond(r) < 1.0 / np.finfo(float).eps:
        return ()
    if np.min(np.linalg.eigvalsh(r)) <= np.finfo(float).eps * np.linalg.norm(b.T @ q @ b, 2):
        return tuple(m for m in methods if m.name == "spectral")
    return methods


def _gain(a: np.ndarray, b: np.ndarray, r: np.ndarray, x: np.ndarray) -> np.ndarray:
    """`dare.gain`, with a singular R + B^T X B (a singular R in a direction X does not weigh) said so."""
    try:
        return gain(a, b, r, x)
    except np.linalg.LinAlgError:
        raise RiccatiError("R + B^T X B is singular: R is singular in a direction that X does not weigh", "r") from None


def _scipy(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    try:
        return np.asarray(linalg.solve_discrete_are(a, b, q, r))
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise RiccatiError(f"no stabilising Riccati solution: {exc}") from None


def _checked(
    a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, x: np.ndarray | None
) -> tuple[float, np.ndarray | None]:
    """(residual, x symmetrised): what dlqr returns and its residual, inf for no answer (none, or one whose
    R + B^T X B is singular: it has no gain)."""
    if x is None:
        return np.inf, None
    if not np.array_equal(x, x.T):  # (a method's own answer usually is symmetric already: no copy then)
        x = 0.5 * (x + x.T)
    try:
        res = residual(a, b, q, r, x)
    except np.linalg.LinAlgError:
        return np.inf, x
    return (res if np.isfinite(res) else np.inf), x

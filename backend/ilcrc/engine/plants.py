"""Plants {A, B, C, D} with sample time dt (eq. (1)): the gantry axis of Section 5 and user models."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["GANTRY_CYCLE_S", "GANTRY_DT", "Plant", "canonical_form", "gantry_axis", "gantry_tf"]

GANTRY_DT = 0.01
"""Sample time of the rig (100 Hz)."""
GANTRY_CYCLE_S = 2.0
"""Duration of one pick-and-place cycle (one trial / period)."""


@dataclass(frozen=True)
class Plant:
    """Discrete LTI plant x(i+1) = A x(i) + B u(i), y(i) = C x(i) + D u(i) (eq. (2)).

    a : (n, n), b : (n, p), c : (m, n), d : (m, p) arrays; dt in seconds.
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    dt: float

    def __post_init__(self) -> None:
        n = self.a.shape[0]
        _check_shape("A", self.a, (n, n))
        _check_shape("B", self.b, (n, None))
        _check_shape("C", self.c, (None, n))
        _check_shape("D", self.d, (self.c.shape[0], self.b.shape[1]))
        for name, mat in (("A", self.a), ("B", self.b), ("C", self.c), ("D", self.d)):
            if not np.all(np.isfinite(mat)):
                raise ValueError(f"state-space matrix {name} has non-finite entries")
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"sample time dt must be positive and finite, got {self.dt}")

    @property
    def n(self) -> int:
        return self.a.shape[0]

    @property
    def p(self) -> int:
        return self.b.shape[1]

    @property
    def m(self) -> int:
        return self.c.shape[0]

    @classmethod
    def from_tf(cls, num: list[float], den: list[float], dt: float) -> Plant:
        """SISO P(z) = num(z)/den(z) in controller canonical form (`canonical_form`)."""
        if len(num) > len(den):
            raise ValueError(f"transfer function is improper: num has degree {len(num) - 1}, den {len(den) - 1}")
        if den[0] == 0:
            raise ValueError("leading coefficient of den must be non-zero")
        return cls.of_matrices(*canonical_form(num, den), dt)

    @classmethod
    def from_zpk_continuous(cls, zeros: list[complex], poles: list[complex], gain: float, dt: float) -> Plant:
        """Continuous P(s) = k prod(s - z)/prod(s - p), discretised by zero-order hold."""
        if len(zeros) > len(poles):
            raise ValueError(f"continuous plant is improper: {len(zeros)} zeros, {len(poles)} poles")
        from scipy import signal  # here, not at the top: 0.5 s to import (scipy.stats with it)

        num, den = signal.zpk2tf(zeros, poles, gain)
        a, b, c, d = signal.tf2ss(np.real_if_close(num), np.real_if_close(den))
        ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), dt, method="zoh")
        return cls.of_matrices(ad, bd, cd, dd, dt)

    @classmethod
    def of_matrices(cls, a: ArrayLike, b: ArrayLike, c: ArrayLike, d: ArrayLike, dt: float) -> Plant:
        """{A, B, C, D} as 2-D float arrays."""
        a2, b2, c2, d2 = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (a, b, c, d))
        return cls(a2, b2, c2, d2, dt=dt)

    def perturbed(self, *, gain: float = 1.0, pole_scale: float = 0.0) -> Plant:
        """A 'true plant' for robustness studies: C, D scaled by `gain`, every pole scaled by (1 + pole_scale)."""
        return Plant((1.0 + pole_scale) * self.a, self.b, gain * self.c, gain * self.d, self.dt)


def canonical_form(num: ArrayLike, den: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """{A, B, C, D} of num/den (in z, or in s before a hold), num no longer than den, in controller canonical
    form: both divided by den[0] = a_0, A's first row -a_1 .. -a_n, ones below its diagonal, B = e_1, D = b_0 and
    C_j = b_j - b_0 a_j (num's coefficients b_j padded in front to den's length); a static gain (den of length 1)
    has one state, A = B = C = 0. The realisation `scipy.signal.tf2ss` gives, to the bit
    (tests/engine/test_plants.py); scipy.signal itself is not imported for it."""
    den_k = np.asarray(den, dtype=float)
    a_k = den_k / den_k[0]
    b_k = np.asarray(num, dtype=float) / den_k[0]
    b_k = np.concatenate([np.zeros(a_k.size - b_k.size), b_k])
    d = np.array([[b_k[0]]])
    if a_k.size == 1:
        return np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)), d
    n = a_k.size - 1
    a = np.vstack([-a_k[1:][None, :], np.eye(n - 1, n)])
    b = np.eye(n, 1)
    c = b_k[None, 1:] - b_k[0] * a_k[None, 1:]
    return a, b, c, d


def gantry_tf() -> tuple[np.ndarray, np.ndarray]:
    """num(z), den(z) of the seed's model of one gantry axis at 100 Hz (Section 5)."""
    k = 0.00029625
    num = k * np.polymul(np.polymul([1, -0.1162, 0.1911], [1, -0.9333, 0.9225]), [1, 0.0619, 0.8731])
    den = np.polymul(np.polymul([1, -1], [1, 0.1141, 0.2479]), np.polymul([1, -1.247, 0.7866], [1, -0.2767, 0.8075]))
    return num, den


def gantry_axis() -> Plant:
    """The seed's gantry axis (`gantry_tf`) in controller canonical form."""
    num, den = gantry_tf()
    return Plant.from_tf(list(num), list(den), GANTRY_DT)


def _check_shape(name: str, mat: np.ndarray, shape: tuple[int | None, int | None]) -> None:
    if mat.ndim != 2:
        raise ValueError(f"state-space matrix {name} must be 2-D, got {mat.ndim}-D")
    for axis, (got, want) in enumerate(zip(mat.shape, shape, strict=True)):
        if want is not None and got != want:
            what = "rows" if axis == 0 else "columns"
            raise ValueError(
                f"state-space matrix {name} has the wrong number of {what}; expected {want} instead of {got}"
            )

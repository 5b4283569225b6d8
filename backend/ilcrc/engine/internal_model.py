"""The internal model Phi of a periodic signal of period N (eqs. (23)-(24)).

One channel: A_w (N x N) is the cyclic shift (ones on the superdiagonal and at (N-1, 0)),
B_w = e_N, C_w = e_1^T, D_w = 1 for current-error feedback or 0 for previous-error feedforward.
Its transfer function is (z^N - 1)^-1 (D_w = 0) or (1 - z^-N)^-1 (D_w = 1).
ILC places I_p (x) Phi in the input space, RC places I_m (x) Phi in the output space.

The band-limited model (`harmonics` H, docs/design.md section 2.1) keeps the DC term and the first H harmonics:
it is the delay line restricted to the shift-invariant subspace spanned by the orthonormal Fourier vectors
V = [1, cos(2 pi h j / N), sin(2 pi h j / N)] / norms (h = 1..H), {V^T A_w V, V^T B_w, C_w V, D_w}: 2H + 1
states, poles 1 and exp(+-2 pi i h / N), and the transfer function of the N-tap model with only those poles kept,
D_w + (1/N) [1/(z - 1) + sum_h (2 cos(theta_h) z - 2) / (z^2 - 2 cos(theta_h) z + 1)],  theta_h = 2 pi h / N.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["D_W", "InternalModel", "fourier_basis", "max_harmonics"]

D_W = {"current": 1.0, "previous": 0.0}
"""D_w of eq. (24) for each error path."""


@dataclass(frozen=True)
class InternalModel:
    """`channels` copies of the one-channel model, states ordered channel by channel."""

    n_samples: int
    channels: int
    error_path: str
    harmonics: int | None = None
    """None: the N-tap delay line; H: the band-limited model of the DC term and harmonics 1..H."""

    def __post_init__(self) -> None:
        if self.harmonics is not None and not 0 <= self.harmonics <= max_harmonics(self.n_samples):
            raise ValueError(
                f"harmonics must be 0..{max_harmonics(self.n_samples)} for N = {self.n_samples}, got {self.harmonics}"
            )

    @property
    def d_w(self) -> float:
        return D_W[self.error_path]

    @property
    def states_per_channel(self) -> int:
        return self.n_samples if self.harmonics is None else 2 * self.harmonics + 1

    @property
    def order(self) -> int:
        return self.states_per_channel * self.channels

    def lines(self, offset: int = 0) -> tuple[int, ...]:
        """Where each channel's N-tap delay line starts, for the model's states placed at `offset` (none for the
        band-limited model)."""
        if self.harmonics is not None:
            return ()
        return tuple(range(offset, offset + self.order, self.n_samples))

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D) of I_channels (x) {A_w, B_w, C_w, D_w} (band-limited: projected on V)."""
        n = self.n_samples
        a_w = np.eye(n, k=1)
        a_w[n - 1, 0] = 1.0
        b_w = np.zeros((n, 1))
        b_w[n - 1, 0] = 1.0
        c_w = np.zeros((1, n))
        c_w[0, 0] = 1.0
        if self.harmonics is not None:
            v = fourier_basis(n, self.harmonics)
            a_w, b_w, c_w = v.T @ a_w @ v, v.T @ b_w, c_w @ v
        eye = np.eye(self.channels)
        return (
            np.kron(eye, a_w),
            np.kron(eye, b_w),
            np.kron(eye, c_w),
            self.d_w * eye,
        )

    def transfer(self, z: complex) -> complex:
        """The closed form of one channel: (z^N - 1)^-1 or (1 - z^-N)^-1; band-limited, the kept poles' terms."""
        n = self.n_samples
        if self.harmonics is None:
            return 1.0 / (z**n - 1.0) if self.error_path == "previous" else 1.0 / (1.0 - z ** (-n))
        cos = np.cos(2.0 * np.pi * np.arange(1, self.harmonics + 1) / n)
        kept = 1.0 / (z - 1.0) + np.sum((2.0 * cos * z - 2.0) / (z * z - 2.0 * cos * z + 1.0))
        return complex(kept / n + self.d_w)


def max_harmonics(n_samples: int) -> int:
    """The most harmonics a band-limited model of period N can keep: those below the Nyquist frequency."""
    return (n_samples - 1) // 2


def fourier_basis(n_samples: int, harmonics: int) -> np.ndarray:
    """V (N, 2H + 1): orthonormal columns 1/sqrt(N), sqrt(2/N) cos(2 pi h j / N), sqrt(2/N) sin(2 pi h j / N)."""
    j = np.arange(n_samples)[:, None]
    theta = 2.0 * np.pi * j * np.arange(1, harmonics + 1) / n_samples
    scale = np.sqrt(2.0 / n_samples)
    cols = np.empty((n_samples, 2 * harmonics + 1))
    cols[:, 0] = 1.0 / np.sqrt(n_samples)
    cols[:, 1::2] = scale * np.cos(theta)
    cols[:, 2::2] = scale * np.sin(theta)
    return cols

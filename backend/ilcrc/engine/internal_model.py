"""The internal model Phi of a periodic signal of period N (eqs. (23)-(24)).

One channel: A_w (N x N) is the cyclic shift (ones on the superdiagonal and at (N-1, 0)),
B_w = e_N, C_w = e_1^T, D_w = 1 for current-error feedback or 0 for previous-error feedforward.
Its transfer function is (z^N - 1)^-1 (D_w = 0) or (1 - z^-N)^-1 (D_w = 1).
ILC places I_p (x) Phi in the input space, RC places I_m (x) Phi in the output space.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["D_W", "InternalModel"]

D_W = {"current": 1.0, "previous": 0.0}
"""D_w of eq. (24) for each error path."""


@dataclass(frozen=True)
class InternalModel:
    """`channels` copies of the one-channel model, states ordered channel by channel."""

    n_samples: int
    channels: int
    error_path: str

    @property
    def d_w(self) -> float:
        return D_W[self.error_path]

    @property
    def order(self) -> int:
        return self.n_samples * self.channels

    def lines(self, offset: int = 0) -> tuple[int, ...]:
        """Where each channel's N-tap delay line starts, for the model's states placed at `offset`."""
        return tuple(range(offset, offset + self.order, self.n_samples))

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D) of I_channels (x) {A_w, B_w, C_w, D_w}."""
        n = self.n_samples
        a_w = np.eye(n, k=1)
        a_w[n - 1, 0] = 1.0
        b_w = np.zeros((n, 1))
        b_w[n - 1, 0] = 1.0
        c_w = np.zeros((1, n))
        c_w[0, 0] = 1.0
        eye = np.eye(self.channels)
        return (
            np.kron(eye, a_w),
            np.kron(eye, b_w),
            np.kron(eye, c_w),
            self.d_w * eye,
        )

    def transfer(self, z: complex) -> complex:
        """The closed form of one channel: (z^N - 1)^-1 or (1 - z^-N)^-1."""
        if self.error_path == "previous":
            return 1.0 / (z**self.n_samples - 1.0)
        return 1.0 / (1.0 - z ** (-self.n_samples))

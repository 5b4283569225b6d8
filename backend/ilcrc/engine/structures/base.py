"""What a controller structure is: the object that owns its design, its H(z), its per-sample loop, its
weight sizes and what it can be asked for (error paths, observer weights)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ..errors import DesignError
from ..internal_model import InternalModel
from ..scheme import Scheme

if TYPE_CHECKING:
    from ..controller import Design
    from ..loops import Loop
    from ..plants import Plant
    from ..riccati import LqrSolution

__all__ = ["OBSERVER_WEIGHTS", "Lqr", "Structure", "Weighting"]

Weighting = dict[str, np.ndarray]
"""The LQR weight matrices of a design: q = diag(Q1, Q2) and r (cost (32)); qo and ro of its estimator."""
Lqr = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, str], "LqrSolution"]
"""lqr(a, b, q, r, what): the design's Riccati solver; `what` names the equation in its DesignError."""
OBSERVER_WEIGHTS = ("qo1", "qo2", "ro")


class Structure(ABC):
    """One controller structure of the paper (a mode and a number of internal models), or a later family.

    Subclasses set the class attributes and implement `design_around`, `equivalent_h` and `loop`.
    """

    mode: ClassVar[str]
    """"ilc" (the plant reset between trials, Phi in the input space) or "rc" (no reset, the output space)."""
    models: ClassVar[int]
    section: ClassVar[str]
    title: ClassVar[str]
    error_paths: ClassVar[tuple[str, ...]] = ("current", "previous")
    """The error paths it can be designed with: D_w = 1 (current) and D_w = 0 (previous) of eq. (24)."""
    observer_weights: ClassVar[tuple[str, ...]] = OBSERVER_WEIGHTS
    """Which of qo1, qo2, ro its design reads."""

    @property
    def key(self) -> tuple[str, int]:
        return self.mode, self.models

    def channels(self, plant: Plant) -> int:
        """Channels of the internal model: the inputs for ILC, the outputs for RC."""
        return plant.p if self.mode == "ilc" else plant.m

    def input_weight_size(self, plant: Plant) -> int:
        """Entries of r: the LQR problem's inputs (the plant inputs, unless overridden)."""
        return plant.p

    def weight_sizes(self, plant: Plant, n_samples: int, harmonics: int | None = None) -> dict[str, int]:
        """The entries each weight list must have (a scalar q stands for q I): q1 weighs the internal model
        (N states per channel, 2 harmonics + 1 when band-limited), q2 the plant states, r the inputs of the LQR
        problem; observer weights (qo1, qo2, ro likewise) where the design reads them."""
        order = (n_samples if harmonics is None else 2 * harmonics + 1) * self.channels(plant)
        observer = {"qo1": order, "qo2": plant.n, "ro": plant.m}
        sizes = {"weights.q1": order, "weights.q2": plant.n, "weights.r": self.input_weight_size(plant)}
        return sizes | {f"observer.{name}": observer[name] for name in self.observer_weights}

    def check(self, plant: Plant) -> None:
        """DesignError for a plant this structure cannot take (the mode's channel rule)."""
        if self.mode == "ilc" and plant.p != plant.m:
            raise DesignError(
                "plant",
                f"ILC places I_p (x) Phi in the input space and observes it through m outputs: with "
                f"p = {plant.p} > m = {plant.m} its modes are not detectable, so ILC needs p = m",
            )

    def design(
        self,
        scheme: Scheme,
        plant: Plant,
        n_samples: int,
        weighting: Weighting,
        lqr: Lqr,
        *,
        harmonics: int | None = None,
    ) -> Design:
        """The controller, gains and spectra for `plant` with N = n_samples; `harmonics` H makes its internal
        model the band-limited one (`internal_model.InternalModel`)."""
        im = InternalModel(n_samples, self.channels(plant), scheme.error_path, harmonics)
        return self.design_around(scheme, plant, im, weighting, lqr)

    @abstractmethod
    def design_around(self, scheme: Scheme, plant: Plant, im: InternalModel, weighting: Weighting, lqr: Lqr) -> Design:
        """The design of this structure around its internal model `im` (I_c (x) Phi on the mode's channels)."""

    def state_feedback(self, lqr: Lqr, a: np.ndarray, b: np.ndarray, weighting: Weighting) -> LqrSolution:
        """The state feedback of cost (32): dlqr(a, b, diag(Q1, Q2), R); its K is the solution's k."""
        return lqr(a, b, weighting["q"], weighting["r"], f"the state feedback of Section {self.section}")

    def estimator(
        self, lqr: Lqr, a: np.ndarray, c: np.ndarray, weighting: Weighting, what: str = "the estimator"
    ) -> LqrSolution:
        """The estimator of (a, c) by the dual LQR dlqr(a^T, c^T, Qo, Ro); its gain is the solution's k^T."""
        return lqr(a.T, c.T, weighting["qo"], weighting["ro"], f"{what} of Section {self.section}")

    @abstractmethod
    def equivalent_h(self, des: Design, zs: np.ndarray) -> np.ndarray:
        """H(z) at the points zs, (len(zs), k, k) with k the channels of Phi (see `analysis`)."""

    @abstractmethod
    def loop(self, des: Design) -> Loop:
        """The per-sample controller of `des` in its own coordinates (see `stepper`)."""

"""The checks of a baseline spec that need only the plant's sizes (microseconds), each naming its field."""

from __future__ import annotations

from ..errors import DesignError
from ..plants import Plant
from .learning import BaselineScheme, LearningSpec, PhaseLead, PlugInRc, PType
from .qfilter import half_width

__all__ = ["check_inputs"]


def check_inputs(scheme: BaselineScheme, plant: Plant, n_samples: int, learning: LearningSpec | None) -> None:
    """ILC families need p = m (a square G_r); a Q-filter's cut-off must lie below the Nyquist frequency, a
    lead within the trial."""
    if scheme.mode == "ilc" and plant.p != plant.m:
        raise DesignError(
            "plant", f"lifted ILC needs as many inputs as outputs (a square G), got p = {plant.p}, m = {plant.m}"
        )
    nyquist, slowest = 0.5 / plant.dt, 1.0 / (n_samples * plant.dt)
    cutoff = getattr(learning, "q_cutoff_hz", None)
    if isinstance(learning, PType | PlugInRc) and cutoff is not None and not slowest <= cutoff < nyquist:
        raise DesignError(
            "learning.q_cutoff_hz",
            f"{cutoff:g} Hz is not between 1 / (N dt) = {slowest:g} Hz (the Q-filter would be longer than a trial) "
            f"and the Nyquist frequency {nyquist:g} Hz",
        )
    if isinstance(learning, PhaseLead | PlugInRc) and learning.lead >= n_samples:
        raise DesignError("learning.lead", f"{learning.lead} samples is not within a trial of N = {n_samples}")
    if isinstance(learning, PlugInRc):
        half = 0 if cutoff is None else half_width(cutoff, plant.dt)
        if learning.lead + half > n_samples - 1:
            raise DesignError(
                "learning.lead",
                f"lead {learning.lead} plus the Q-filter's half-width {half} must be at most N - 1 = {n_samples - 1}"
                " (the plug-in RC must stay causal)",
            )

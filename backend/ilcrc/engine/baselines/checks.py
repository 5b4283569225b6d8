"""The checks of a baseline spec that need only the plant's sizes (microseconds), each naming its field: the
mode's channel rule and the parameters every family may have (a Q-filter's cut-off, a lead), then the family's
own (`family.Family.check`)."""

from __future__ import annotations

from ..errors import DesignError
from ..plants import Plant
from .family import family_of
from .learning import LearningSpec

__all__ = ["check_inputs"]


def check_inputs(family: str, plant: Plant, n_samples: int, learning: LearningSpec) -> None:
    """ILC families need p = m (a square G_r); a Q-filter's cut-off must lie below the Nyquist frequency, a
    lead within the trial."""
    record = family_of(family)
    if record.mode == "ilc" and plant.p != plant.m:
        raise DesignError(
            "plant", f"lifted ILC needs as many inputs as outputs (a square G), got p = {plant.p}, m = {plant.m}"
        )
    nyquist, slowest = 0.5 / plant.dt, 1.0 / (n_samples * plant.dt)
    cutoff = getattr(learning, "q_cutoff_hz", None)
    if cutoff is not None and not slowest <= cutoff < nyquist:
        raise DesignError(
            "learning.q_cutoff_hz",
            f"{cutoff:g} Hz is not between 1 / (N dt) = {slowest:g} Hz (the Q-filter would be longer than a trial) "
            f"and the Nyquist frequency {nyquist:g} Hz",
        )
    lead = getattr(learning, "lead", None)
    if lead is not None and lead >= n_samples:
        raise DesignError("learning.lead", f"{lead} samples is not within a trial of N = {n_samples}")
    if record.check is not None:
        record.check(plant, n_samples, learning)

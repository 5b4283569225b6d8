"""The limits every Riccati method shares: the accepted residual, the doubling cap, the Schur certificate."""

from __future__ import annotations

__all__ = ["CERTIFY", "MAX_DOUBLINGS", "RESIDUAL_TOL"]

RESIDUAL_TOL = 1e-10
"""Largest accepted relative DARE residual ||defect||_F / max(1, ||X||_F)."""
MAX_DOUBLINGS = 80
"""Most doubling steps of the SDA, structured and dense together (2^80 steps of the closed loop)."""
CERTIFY = 1e-12
"""||A_k|| below this (relative to max(1, ||A||)) ends a doubling iteration and certifies a Schur closed loop."""

"""Discrete algebraic Riccati equations and LQR gains, with the answer checked.

X = A^T X A - A^T X B (R + B^T X B)^-1 B^T X A + Q,   K = (R + B^T X B)^-1 B^T X A,   A - B K Schur.

One module per concept:
    solve       `dlqr`: tries the methods in turn, checks the residual (and the Schur closed loop), remembers
                the answer; `scipy_dlqr`, scipy's answer as it is (the benchmark's baseline)
    spectral    the DARE of a delay-line system from its closed-loop poles (the augmented designs)
    pencil      its reduced pencil M(lam), chi'/chi and null vectors, compiled
    structured  the SDA with its early doublings kept sparse + low rank
    doubling    the dense SDA
    solutions   the remembered solutions (memory, and a directory shared by processes)
    dare        the equation: defect, relative residual, gain; `Attempt`, what a method returns
    sparsity    the nonzeros of the augmented systems' mostly-zero A and Q, found in one quick scan
    limits      the residual tolerance, the doubling cap and the Schur certificate, shared by all
"""

from .dare import Attempt, defect, gain, residual
from .doubling import dense_sda
from .limits import CERTIFY, MAX_DOUBLINGS, RESIDUAL_TOL
from .solve import METHODS, LqrSolution, Method, RiccatiError, Solver, dlqr, scipy_dlqr
from .structured import structured_sda

__all__ = [
    "CERTIFY",
    "MAX_DOUBLINGS",
    "METHODS",
    "RESIDUAL_TOL",
    "Attempt",
    "LqrSolution",
    "Method",
    "RiccatiError",
    "Solver",
    "defect",
    "dense_sda",
    "dlqr",
    "gain",
    "residual",
    "scipy_dlqr",
    "structured_sda",
]

"""H(z) of the two-model designs at the analysis's 512 points: through the delay line against the Schur form.

    .venv/bin/python bench/equivalent_h.py                 # N = 200 and 2000, medians of 3
    .venv/bin/python bench/equivalent_h.py --samples 800 --repeats 5

For ILC and RC with two internal models (Sections 3.1, 3.2), times `analysis.equivalent_h` (the controller's
F = Aa - U Vt evaluated by partial fractions over the delay line, `freqresp.closed_loop_freqresp`) and, as the
baseline of the same run, the same H from the dense F by its Schur form (`freqresp.freqresp`), with the
largest relative difference between the two. One BLAS thread, as the service's workers have.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable

import numpy as np

from ilcrc.engine import design_axes
from ilcrc.engine.analysis import H_POINTS, equivalent_h
from ilcrc.engine.freqresp import freqresp, loop_h, plant_response
from ilcrc.engine.threads import one_blas_thread


def _median(f: Callable[[], np.ndarray], repeats: int) -> tuple[float, np.ndarray]:
    times, out = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - start)
    assert out is not None
    return statistics.median(times), out


def _schur_h(des, zs: np.ndarray) -> np.ndarray:
    """H from the dense F: (27) T = L P for ILC, (36) T = P R for RC."""
    k, lo, f = des.gains["K"], des.gains["Lo"], des.gains["F"]
    ilc = des.scheme.mode == "ilc"
    block = freqresp(f, lo, k if ilc else -k, np.zeros((k.shape[0], lo.shape[1])), zs)
    p = plant_response(des.plant, zs)
    return loop_h(block @ p if ilc else p @ block, des.internal_model.d_w)


@one_blas_thread
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, nargs="+", default=[200, 2000])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    zs = np.exp(1j * np.pi * (np.arange(H_POINTS) + 0.5) / H_POINTS)
    print(f"{'scheme':16s} {'N':>5s} {'line s':>8s} {'Schur s':>8s} {'ratio':>7s} {'rel. diff':>10s}")
    for n_samples in args.samples:
        for mode in ("ilc", "rc"):
            scheme = {"mode": mode, "models": 2, "error_path": "current"}
            ((_, des),) = design_axes({"scheme": scheme, "samples": n_samples, "axes": {"x": {}}})
            line_s, h = _median(lambda des=des: equivalent_h(des, zs), args.repeats)
            schur_s, expected = _median(lambda des=des: _schur_h(des, zs), args.repeats)
            diff = float(np.abs(h - expected).max() / np.abs(expected).max())
            key = f"{mode}-2-current"
            print(f"{key:16s} {n_samples:5d} {line_s:8.3f} {schur_s:8.3f} {schur_s / line_s:6.0f}x {diff:10.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

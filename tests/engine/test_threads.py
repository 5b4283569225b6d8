"""A run's numbers do not depend on whether numpy was imported before ilcrc (the BLAS thread count)."""

from __future__ import annotations

import os
import subprocess
import sys

from threadpoolctl import threadpool_info

from ilcrc.engine import run

SPEC = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 10}
_NUMPY_FIRST = f"""
import sys
import numpy  # before ilcrc: its one-thread environment comes too late for this process's BLAS
import ilcrc.engine
result = ilcrc.engine.run({SPEC!r})
sys.stdout.write(b"".join(a.mse.tobytes() for a in result.axes.values()).hex())
"""
_BLAS_ENV = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def _mse_hex() -> str:
    return b"".join(a.mse.tobytes() for a in run(SPEC).axes.values()).hex()


def test_numpy_imported_first_with_threaded_blas_gives_the_same_bits():
    env = {k: v for k, v in os.environ.items() if k not in _BLAS_ENV} | {"OPENBLAS_NUM_THREADS": "2"}
    done = subprocess.run([sys.executable, "-c", _NUMPY_FIRST], capture_output=True, text=True, timeout=120, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stdout == _mse_hex()


def test_the_pin_holds_only_during_a_run():
    before = [info["num_threads"] for info in threadpool_info()]
    _mse_hex()
    assert [info["num_threads"] for info in threadpool_info()] == before

"""The warm-up run that compiles, or loads, every compiled kernel of the engine once.

The kernels (numba, `cache=True`) are the spectral Riccati solver's reduced pencil M(lambda)
(`riccati/pencil.py`), the delay-line trial maps' zero-line loop (`zero_line.py`) and the rig's
sample-by-sample elements (`rig/kernel.py`). Their first use on a machine compiles them (tens of seconds of
CPU on two busy cores) and caches the machine code beside each module; later processes load it in a fraction
of a second. `python -m ilcrc.engine.warm_up` pays that once at install (scripts/bootstrap.sh, the image
build), so no run, test or service worker start does.
"""

from __future__ import annotations

from typing import Any

from .run import run

__all__ = ["WARM_UP", "warm"]

WARM_UP: dict[str, Any] = {
    "scheme": {"mode": "ilc", "models": 2, "error_path": "current"},
    "samples": 20,
    "trials": 2,
    "axes": {"x": {}, "y": {"rig": {"friction": {}}}},
}
"""The default scheme at a small N, one axis on the delay lines and one through the rig's kernel: every
kernel is used once."""


def warm() -> None:
    """Run `WARM_UP`: every compiled kernel is compiled, or loaded from its cache."""
    run(WARM_UP)


if __name__ == "__main__":
    warm()

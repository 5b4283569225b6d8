"""The warm-up run that compiles, or loads, every compiled kernel of the engine once.

The kernels (numba, `cache=True`) are the spectral Riccati solver's reduced pencil M(lambda)
(`riccati/pencil.py`), the delay-line trial maps' zero-line loop (`zero_line.py`) and the rig's
sample-by-sample elements (`rig/kernel.py`). Their first use on a machine compiles them (tens of seconds of
CPU on two busy cores) and caches the machine code beside each module; later processes load it in a fraction
of a second. `python -m ilcrc.engine.warm_up` pays that once at install (scripts/bootstrap.sh, the image
build), so no run, test or service worker start does.
"""

from __future__ import annotations

import time
from typing import Any

from numba.core.dispatcher import Dispatcher

from . import zero_line
from .riccati import pencil
from .rig import kernel
from .run import run

__all__ = ["WARM_UP", "compiled_now", "kernels", "warm"]

WARM_UP: dict[str, Any] = {
    "scheme": {"mode": "ilc", "models": 2, "error_path": "current"},
    "samples": 20,
    "trials": 2,
    "axes": {"x": {}, "y": {"rig": {"friction": {}}}},
}
"""The default scheme at a small N, one axis on the delay lines and one through the rig's kernel: every
kernel is used once."""


def kernels() -> list[Dispatcher]:
    """The compiled functions of the three kernel modules."""
    return [f for module in (pencil, zero_line, kernel) for f in vars(module).values() if isinstance(f, Dispatcher)]


def compiled_now() -> int:
    """How many kernel signatures this process compiled because its cache did not have them."""
    return sum(sum(f.stats.cache_misses.values()) for f in kernels())


def warm() -> int:
    """Run `WARM_UP`: every compiled kernel is compiled, or loaded from its cache; how many had to be compiled
    (not in the cache: the first use after an install)."""
    before = compiled_now()
    run(WARM_UP)
    return compiled_now() - before


def _main() -> None:
    started = time.monotonic()
    compiled = warm()
    where = sorted({str(f.stats.cache_path) for f in kernels()})
    done = f"compiled {compiled} kernels in {time.monotonic() - started:.0f} s" if compiled else "kernels cached"
    print(f"{done}: {', '.join(where)}")


if __name__ == "__main__":
    _main()

"""ilcrc: iterative learning and repetitive control in one internal-model setting.

`ilcrc.engine` designs and simulates (`run(spec)`); `ilcrc.compare(results)` draws several runs' MSE curves on
one axis. Importing `ilcrc` alone loads neither numpy nor matplotlib (the CLI's `--help` stays fast).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .engine import RunResult

from .version import __version__

__all__ = ["__version__", "compare"]

# One BLAS thread unless the user chose otherwise, set before numpy loads: results must not depend on the
# thread count (it changes the last digit of a run), and at these sizes one thread is also the faster
# choice on a shared machine (measured: a 20-trial run took 15 s threaded, 0.8 s single, at load 10).
for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")


def compare(
    results: Sequence[RunResult] | Mapping[str, RunResult], *, ax: Axes | None = None, title: str | None = None
) -> Figure:
    """Several runs' MSE per trial on one log axis with a legend (labels: the mapping's keys, or each
    run's scheme); into `ax` if given. Returns the figure (`engine.result.compare`)."""
    from .engine.result import compare as draw

    return draw(results, ax=ax, title=title)

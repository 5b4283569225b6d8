"""A stable design converges: on the gantry, every ILC variant with its default weights ends at
least 1e3 below its first trial; RC learns too (slower: no reset, the 17 Hz modes)."""

from __future__ import annotations

import numpy as np
import pytest

from ilcrc.engine import VARIANTS, run


@pytest.mark.parametrize("variant", VARIANTS, ids=lambda v: v.scheme.key)
def test_default_weights_converge_on_the_gantry(variant) -> None:
    result = run({"scheme": variant.scheme.model_dump(), "trials": 200})
    mse = result.mse
    assert np.all(np.isfinite(mse))
    if variant.scheme.mode == "ilc":
        assert mse[-1] <= 1e-3 * mse[0]
    else:
        assert mse[-1] < 0.1 * mse[0]
    assert result.effort.shape == (200,) and result.peak.shape == (200,)
    for axis in result.axes.values():
        assert axis.y.shape == (200, 200, 1) and axis.u.shape == (200, 200, 1)

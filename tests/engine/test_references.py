"""The rig's pick-and-place references (docs/design.md, section 5.5), for any N."""

from __future__ import annotations

import numpy as np
import pytest

from ilcrc.engine.references import pick_and_place, satisfies_condition_22


@pytest.mark.parametrize("n", [200, 2000, 333])
@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_condition_22_start_at_zero_and_rest_at_the_end(axis: str, n: int) -> None:
    ref = pick_and_place(axis, n)
    assert ref.shape == (n,)
    assert satisfies_condition_22(ref, rest=max(1, n // 200))


def test_shapes_match_the_rig_at_100_hz() -> None:
    t = np.arange(200) * 0.01
    x, y, z = (pick_and_place(a, 200) for a in "xyz")
    assert x.max() == pytest.approx(0.0359, rel=1e-3) and t[np.argmax(x)] == pytest.approx(1.22, abs=0.011)
    assert np.all(x[t >= 1.97] == 0.0)
    assert y.max() == pytest.approx(0.150, rel=1e-6) and t[np.argmax(y)] == pytest.approx(1.0, abs=0.011)
    peaks = [t[np.argmax(np.where(t < 1.0, z, 0))], t[np.argmax(np.where(t >= 1.0, z, 0))]]
    assert peaks == pytest.approx([0.5, 1.5], abs=0.011)
    assert z.max() == pytest.approx(0.010, rel=1e-6)


def test_same_motion_at_1_khz() -> None:
    slow, fast = pick_and_place("y", 200), pick_and_place("y", 2000)
    np.testing.assert_allclose(fast[::10], slow, atol=1e-12)

"""Every script in examples/ runs as a user would run it (its own process, a headless matplotlib backend)
and writes its figures."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # left out of --quick: each example in a subprocess

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
FIGURES = {
    "paper_comparison.py": ["paper_comparison.png"],
    "own_plant.py": ["own_plant_mse.png", "own_plant_last_trial.png"],
    "sweep_q1.py": ["sweep_q1.png"],
}


def test_every_example_is_tested() -> None:
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(FIGURES)


@pytest.mark.parametrize("script", sorted(FIGURES))
def test_the_example_runs_and_writes_its_figures(script: str, tmp_path: Path) -> None:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / script), "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    for name in FIGURES[script]:
        figure = tmp_path / name
        assert figure.is_file() and figure.stat().st_size > 10_000, name
        assert f"wrote {tmp_path}" in proc.stdout

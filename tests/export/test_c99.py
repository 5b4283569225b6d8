"""The C99 export compiles cleanly (gcc -std=c99 -O2 -Wall -Wextra -Werror), needs nothing of libc but memset, and
its step, driven through two trials (ILC with its reset, RC continuous) with the inputs the Python Stepper gets,
gives the Stepper's u to 1e-12 of its size: the seven schemes, a band-limited model and a coupled 2x2 plant."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ilcrc.export import controller_export, export_files

from .cases import CASES, case_id, python_inputs, stepper_outputs, tolerance

CFLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror"]

DRIVER = """\
#include <stdio.h>
#include "ilcrc_controller.h"

/* Reads the trial count, then per sample r and y; writes u. reset() between trials (a no-op for RC). */
int main(void)
{
    static ilcrc_AXIS_state s;
    double r[ILCRC_BIG_OUTPUTS], y[ILCRC_BIG_OUTPUTS], u[ILCRC_BIG_INPUTS];
    int trials, k, i;
    if (fread(&trials, sizeof trials, 1, stdin) != 1) {
        return 1;
    }
    ilcrc_AXIS_init(&s);
    for (k = 0; k < trials; ++k) {
        if (k > 0) {
            ilcrc_AXIS_reset(&s);
        }
        for (i = 0; i < ILCRC_BIG_N; ++i) {
            if (fread(r, sizeof r, 1, stdin) != 1 || fread(y, sizeof y, 1, stdin) != 1) {
                return 1;
            }
            ilcrc_AXIS_step(&s, r, y, u);
            fwrite(u, sizeof u, 1, stdout);
        }
    }
    return 0;
}
"""


def _gcc() -> str:
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.fail("gcc is not installed: scripts/test.sh installs Debian's gcc for the C export's tests")
    return gcc


def _compile(gcc: str, args: list[str]) -> None:
    done = subprocess.run([gcc, *args], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize("spec", CASES, ids=case_id)
def test_the_compiled_step_is_the_stepper(spec: dict, tmp_path: Path) -> None:
    gcc = _gcc()
    name, r, y = python_inputs(spec)
    for file, data in export_files(controller_export(spec), "c").items():
        (tmp_path / file).write_bytes(data)
    source = (tmp_path / "ilcrc_controller.c").read_text()
    includes = {line.split()[1] for line in source.splitlines() if line.startswith("#include")}
    assert includes == {'"ilcrc_controller.h"', "<string.h>"}
    _compile(gcc, [*CFLAGS, "-c", str(tmp_path / "ilcrc_controller.c"), "-o", str(tmp_path / "controller.o")])
    undefined = subprocess.run(["nm", "-u", str(tmp_path / "controller.o")], capture_output=True, text=True, check=True)
    assert {line.split()[-1] for line in undefined.stdout.splitlines()} <= {"memset"}  # no heap, no libm, no stdio
    driver = DRIVER.replace("BIG", name.upper()).replace("AXIS", name)
    (tmp_path / "driver.c").write_text(driver)
    _compile(
        gcc,
        [
            *CFLAGS,
            "-I",
            str(tmp_path),
            str(tmp_path / "driver.c"),
            str(tmp_path / "controller.o"),
            "-o",
            str(tmp_path / "driver"),
        ],
    )
    feed = np.int32(r.shape[0]).tobytes() + np.concatenate([r, y], axis=2).astype("<f8").tobytes()
    done = subprocess.run([str(tmp_path / "driver")], input=feed, capture_output=True, timeout=60, check=True)
    expected = stepper_outputs(spec, r, y)
    compiled = np.frombuffer(done.stdout, dtype="<f8").reshape(expected.shape)
    assert np.max(np.abs(compiled - expected)) <= tolerance(spec) * np.max(np.abs(expected))
    assert np.max(np.abs(expected[1])) > 0.0  # the second trial acts: the reset (or the carried state) is exercised

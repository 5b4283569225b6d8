"""The exported C99 controller's step against the Python `Stepper.step`, per variant, in the same run.

    .venv/bin/python bench/export.py [--samples 2000] [--steps 20000] [--variants ilc-2-current,rc-2-current]

For each variant (default weights, the gantry's X axis, N = --samples), the spec is designed once, exported as C
(`ilcrc.export`), compiled with gcc -std=c99 -O2 -Wall -Wextra -Werror beside a small timing driver, and both steps
are fed the axis's reference as r and y = 0 for --steps samples (a step has no data-dependent branch). Each call is
timed on its own: time.perf_counter around `Stepper.step`, clock_gettime(CLOCK_MONOTONIC) around `ilcrc_x_step`.
Prints median and p99 in microseconds and the ratio Stepper / compiled of the p99s; the aim is a compiled p99 of
at most 5 us at N = 2000. The load (`os.getloadavg`) is printed with the table.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ilcrc.engine import VARIANTS, Stepper, design_axes
from ilcrc.export import controller_export, export_files

__all__ = ["main"]

DRIVER = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "ilcrc_controller.h"

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    static ilcrc_x_state s;
    double y[ILCRC_X_OUTPUTS] = {0.0}, u[ILCRC_X_INPUTS], *times, sink = 0.0;
    struct timespec t0, t1;
    long steps = argc > 1 ? atol(argv[1]) : 20000, i;
    times = malloc(sizeof(double) * (size_t)steps);
    if (times == NULL) {
        return 1;
    }
    ilcrc_x_init(&s);
    for (i = 0; i < steps; ++i) {
        const double *r = ilcrc_x_reference + (i % ILCRC_X_N) * ILCRC_X_OUTPUTS;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        ilcrc_x_step(&s, r, y, u);
        clock_gettime(CLOCK_MONOTONIC, &t1);
        times[i] = (double)(t1.tv_sec - t0.tv_sec) * 1e6 + (double)(t1.tv_nsec - t0.tv_nsec) * 1e-3;
        sink += u[0];
    }
    qsort(times, (size_t)steps, sizeof(double), cmp);
    printf("%.4f %.4f %g\n", times[steps / 2], times[(long)(0.99 * (double)(steps - 1))], sink);
    free(times);
    return 0;
}
"""


def _compiled(spec: dict, steps: int, work: Path) -> tuple[float, float]:
    """Median and p99 (us) of the compiled step."""
    for name, data in export_files(controller_export(spec), "c").items():
        (work / name).write_bytes(data)
    (work / "driver.c").write_text(DRIVER)
    flags = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror"]
    sources = [str(work / "driver.c"), str(work / "ilcrc_controller.c")]
    subprocess.run(["gcc", *flags, "-I", str(work), *sources, "-o", str(work / "bench")], check=True)
    out = subprocess.run([str(work / "bench"), str(steps)], capture_output=True, text=True, check=True)
    median, p99, _ = out.stdout.split()
    return float(median), float(p99)


def _python(spec: dict, steps: int) -> tuple[float, float]:
    """Median and p99 (us) of Stepper.step."""
    ((problem, des),) = design_axes(spec)
    stepper = Stepper(des)
    r = problem.reference
    times = []
    for i in range(steps):
        e = r[i % r.shape[0]]
        t0 = time.perf_counter()
        stepper.step(e)
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e6, float(np.percentile(times, 99)) * 1e6


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=2000, help="N (default 2000)")
    parser.add_argument("--steps", type=int, default=20000, help="timed samples per step function")
    parser.add_argument("--variants", help="comma-separated variant keys (default: all seven)")
    args = parser.parse_args(argv)
    chosen = args.variants.split(",") if args.variants else [v.scheme.key for v in VARIANTS]
    print(f"N = {args.samples}, {args.steps} timed steps each; load {os.getloadavg()[0]:.2f} (1 min)")
    print(f"{'variant':<16} {'Stepper med':>12} {'p99 us':>8} {'C med':>8} {'p99 us':>8} {'p99 ratio':>10}  aim")
    with tempfile.TemporaryDirectory() as tmp:
        for key in chosen:
            mode, models, path = key.split("-")
            spec = {
                "scheme": {"mode": mode, "models": int(models), "error_path": path},
                "samples": args.samples,
                "axes": {"x": {}},
            }
            py_med, py_p99 = _python(spec, args.steps)
            c_med, c_p99 = _compiled(spec, args.steps, Path(tmp))
            aim = "met" if c_p99 <= 5.0 else "NOT met"
            print(
                f"{key:<16} {py_med:>12.2f} {py_p99:>8.2f} {c_med:>8.3f} {c_p99:>8.3f} {py_p99 / c_p99:>9.1f}x  "
                f"p99 <= 5 us {aim}",
                flush=True,
            )
    print(f"load {os.getloadavg()[0]:.2f} (1 min) at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Nanoseconds per `NAME_step` of the exported C, in a tight C loop, beside `step()` from Python.

The model-free law of the paper's Case 2 (5 RBF nodes, Ts = 1e-3) is exported in double and in
single precision and compiled with the host compiler (-O2), as designed and with the real-loop
options (`REAL_LOOP`: Levant's differentiator of order 2, the regularised power, back-calculation
anti-windup). A C loop calls `NAME_step` along the states of a closed-loop trajectory (10 s of
Case 2, read from memory, so that the law takes the branches of a real loop) and times the calls
with clock_gettime; `step()` is timed from Python along the same states, in the same run. The
goal of the issue is at most 100 ns per step.

Run: .venv/bin/python benchmarks/c_export.py [--calls 2000000]
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import fotsm
from fotsm.export import c_files
from fotsm.export.toolchains import (
    STRICT_FLOATS,
    host_compiler,
    warning_flags,
    write_sources,
)

TIMING_LOOP = """#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "$name.h"

int main(int argc, char **argv)
{
    long calls = argc > 1 ? atol(argv[1]) : 1000000;
    size_t n = 0, cap = 1024, k;
    double (*samples)[3] = malloc(cap * sizeof *samples);
    double t, x0, x1;
    $name_state state;
    $name_real x[2], u = 0, sum = 0;
    struct timespec start, stop;
    long i;
    while (scanf("%lf %lf %lf", &t, &x0, &x1) == 3) {
        if (n == cap) { cap *= 2; samples = realloc(samples, cap * sizeof *samples); }
        samples[n][0] = t; samples[n][1] = x0; samples[n][2] = x1; ++n;
    }
    $name_init(&state);
    clock_gettime(CLOCK_MONOTONIC, &start);
    for (i = 0; i < calls; ++i) {
        k = (size_t)i % n;
        x[0] = ($name_real)samples[k][1];
        x[1] = ($name_real)samples[k][2];
        $name_step(&state, ($name_real)(samples[k][0] + 10.0 * (double)(i / (long)n)), x, &u);
        sum += u;
    }
    clock_gettime(CLOCK_MONOTONIC, &stop);
    printf("%.3f %g\\n", ((double)(stop.tv_sec - start.tv_sec) * 1e9 + (double)(stop.tv_nsec - start.tv_nsec)) / (double)calls, (double)sum);
    free(samples);
    return 0;
}
"""


def case2_law(options: bool) -> fotsm.SampledController:
    """Case 2's model-free law, with the real-loop options or without."""
    law = fotsm.paper_case(2, Ts=1e-3).controller
    if not options:
        return law
    manifold = fotsm.FOTSMManifold(law.manifold.beta, law.manifold.alpha, regularization=1e-3)  # type: ignore[attr-defined]
    return law.replace(
        derivative=fotsm.LevantDifferentiator(lipschitz=200.0, order=2),
        manifold=manifold,
        anti_windup=fotsm.AntiWindup(u_max=5.0),  # below the run's peak |u| of 7.6: it acts
    )


def c_nanoseconds(options: bool, precision: str, states: str, calls: int, folder: Path) -> float:
    """ns per NAME_step of Case 2's model-free law in `precision`, along `states`."""
    name = f"bench_{'options' if options else 'plain'}_{precision}"
    files = c_files(case2_law(options), name, precision)
    source = write_sources(files, folder)
    loop = folder / f"loop_{name}.c"
    loop.write_text(TIMING_LOOP.replace("$name", files.name), encoding="utf-8")
    binary = folder / f"loop_{name}"
    subprocess.run(
        [
            host_compiler(),
            *(flag for flag in warning_flags(files) if flag != "-Werror"),
            *STRICT_FLOATS,
            "-O2",
            str(source),
            str(loop),
            "-o",
            str(binary),
            "-lm",
        ],
        check=True,
    )
    output = subprocess.run([str(binary), str(calls)], input=states, capture_output=True, text=True, check=True).stdout
    return float(output.split()[0])


def python_nanoseconds(options: bool, times: np.ndarray, states: np.ndarray) -> float:
    """ns per `step()` from Python along the same states (the compiled law)."""
    controller = case2_law(options)
    controller.step(0.0, states[0])
    controller.reset()
    started = time.perf_counter_ns()
    for t, x in zip(times, states, strict=True):
        controller.step(t, x)
    return (time.perf_counter_ns() - started) / times.size


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=2_000_000)
    calls = parser.parse_args().calls
    result = fotsm.simulate(fotsm.paper_case(2, Ts=1e-3))
    times, states = result.t[:-1], np.ascontiguousarray(result.x[:-1])
    text = "\n".join(f"{float(t)!r} {float(a)!r} {float(b)!r}" for t, (a, b) in zip(times, states, strict=True))
    print("model-free law, Case 2, 5 RBF nodes, ns per step (goal: C <= 100 ns)")
    for options in (False, True):
        with tempfile.TemporaryDirectory(prefix="fotsm-bench-") as folder:
            double = c_nanoseconds(options, "double", text, calls, Path(folder))
            single = c_nanoseconds(options, "single", text, calls, Path(folder))
        python = python_nanoseconds(options, times, states)
        print("with Levant (order 2), regularisation and anti-windup:" if options else "as designed:")
        print(f"  C, double:          {double:8.1f} ns")
        print(f"  C, single:          {single:8.1f} ns")
        print(f"  step() from Python: {python:8.1f} ns   ({python / double:.0f}x the C double step)")


if __name__ == "__main__":
    main()

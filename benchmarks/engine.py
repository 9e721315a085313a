"""Benchmark of the engine on the paper's Case 2 (Ts = 1e-4, T = 10 s: 100,001 samples).

Prints, measured side by side in one run:
- the same loop as a plain C program (benchmarks/c/case2_loop.c, gcc -O2 -march=native),
- the compiled engine's loop into preallocated arrays (as the C program does), and
  `fotsm.simulate` end to end (allocation and checks included),
- the same closed loop as plain Python `step()` calls with `plant.integrate()` per sample,
- the ratios, ns per sample, and the latency of `step()` from Python for both controllers.

Run: .venv/bin/python benchmarks/engine.py
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import fotsm
from fotsm.simulation.engine import PreparedRun

HERE = Path(__file__).resolve().parent
REPEATS = 30


def best_of(function, repeats: int = REPEATS) -> float:  # type: ignore[no-untyped-def]
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return min(times)


def c_loop(n_samples: int, Ts: float, repeats: int = REPEATS) -> list[float] | None:
    """The C loop's output (best wall time, final x1, x2, last u, best CPU time), or None
    without a C compiler."""
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        return None
    with tempfile.TemporaryDirectory() as folder:
        binary = Path(folder) / "case2_loop"
        subprocess.run([compiler, "-O2", "-march=native", "-o", str(binary), str(HERE / "c" / "case2_loop.c"), "-lm"], check=True)
        fields = subprocess.run(
            [str(binary), str(n_samples), repr(Ts), str(repeats)], check=True, capture_output=True, text=True
        ).stdout.split()
    return [float(field) for field in fields]


def c_reference(n_samples: int, Ts: float) -> tuple[float, np.ndarray] | None:
    """Best wall time of the C loop and its final state, or None without a C compiler."""
    fields = c_loop(n_samples, Ts)
    if fields is None:
        return None
    return fields[0], np.array(fields[1:3])


def python_loop(experiment: fotsm.Experiment) -> None:
    controller, plant, Ts = experiment.controller, experiment.plant, experiment.Ts
    controller.reset()
    x = experiment.x0.copy()
    for k in range(experiment.n_samples()):
        t = k * Ts
        u = controller.step(t, x)
        x = plant.integrate(t, x, u, Ts)


def step_latency(controller: fotsm.SampledController, n_calls: int = 200_000) -> tuple[float, float]:
    """Median and p99 of one `step()` call from Python, in microseconds."""
    x = np.array([0.3, -0.2])
    controller.reset()
    samples = np.empty(n_calls)
    clock = time.perf_counter_ns
    for i in range(n_calls):
        started = clock()
        controller.step(i * 1e-4, x)
        samples[i] = clock() - started
    return float(np.median(samples)) / 1e3, float(np.percentile(samples, 99)) / 1e3


def main() -> None:
    experiment = fotsm.paper_case(2)
    n = experiment.n_samples()
    prepared = PreparedRun(experiment)
    prepared.execute()  # compile or load from the cache
    engine_loop = best_of(prepared.execute)
    end_to_end = best_of(lambda: fotsm.simulate(experiment), 10)
    started = time.perf_counter()
    python_loop(experiment)
    python_seconds = time.perf_counter() - started
    reference = c_reference(n, experiment.Ts)

    print(f"Case 2, Ts = {experiment.Ts:g} s, T = {experiment.T:g} s: {n} samples")
    if reference is not None:
        c_seconds, c_final = reference
        agreement = np.max(np.abs(prepared.x_out[-1] - c_final))
        print(f"  plain C loop (gcc -O2 -march=native)   {1e3 * c_seconds:9.2f} ms   {1e9 * c_seconds / n:7.1f} ns/sample")
    print(f"  fotsm engine loop (preallocated)       {1e3 * engine_loop:9.2f} ms   {1e9 * engine_loop / n:7.1f} ns/sample")
    print(f"  fotsm.simulate() end to end            {1e3 * end_to_end:9.2f} ms   {1e9 * end_to_end / n:7.1f} ns/sample")
    print(f"  Python loop of step() + integrate()    {1e3 * python_seconds:9.2f} ms   {1e9 * python_seconds / n:7.1f} ns/sample")
    if reference is not None:
        print(f"  engine / C                             {engine_loop / c_seconds:9.2f} x   (goal <= 1.5 x)")
        print(f"  simulate() / C                         {end_to_end / c_seconds:9.2f} x")
        print(f"  final state, engine vs C               {agreement:9.2e}   (the same loop; FMA rounding may differ)")
    print(f"  Python step() loop / engine            {python_seconds / engine_loop:9.1f} x")
    for name, controller in (
        ("model-free (Case 2)", experiment.controller),
        ("model-based (Case 1)", fotsm.paper_case(1).controller),
    ):
        median, p99 = step_latency(controller)
        print(f"  step() latency, {name:<22} median {median:5.2f} us   p99 {p99:5.2f} us")


if __name__ == "__main__":
    main()

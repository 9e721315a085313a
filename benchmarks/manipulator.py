"""Benchmark of the two-link manipulator on the compiled engine (10 s at Ts = 1e-3: 10,001 samples).

Prints, measured side by side in one run:
- the one-time costs in this process: compiling the arm's dynamics (`try_compile`, not cached
  on disk) and the first run of each controller (its law and prepare load from numba's cache);
- the engine's loop into preallocated arrays and `fotsm.simulate` end to end, for each
  controller at 1, 2 and 4 RK4 substeps per sample, best of several runs;
- the plant alone (its compiled sample integrator in a compiled loop, the torque held);
- the same closed loop as plain Python `step()` + `plant.integrate()` calls, for the ratio.

Run: .venv/bin/python benchmarks/manipulator.py
"""

from __future__ import annotations

import time

import numpy as np
from engine import best_of  # benchmarks/engine.py: best wall time of repeated calls
from numba import types

import fotsm
from fotsm.kernels.jit import ADVANCE_TYPE, I8, MATRIX, VECTOR, compiled
from fotsm.simulation.engine import PreparedRun
from fotsm.studies.manipulator import CONTROLLERS, manipulator_experiment


@compiled(types.void(ADVANCE_TYPE, VECTOR, VECTOR, VECTOR, types.float64, I8, I8, MATRIX))
def plant_alone(advance, x, u, params, Ts, substeps, n_samples, stages):  # type: ignore[no-untyped-def]
    """The plant over n_samples samples with the input held."""
    for k in range(n_samples):
        advance(k * Ts, x, u, params, Ts, substeps, stages)


def python_loop(experiment: fotsm.Experiment) -> float:
    controller, plant, Ts = experiment.controller, experiment.plant, experiment.Ts
    controller.reset()
    x = experiment.x0.copy()
    started = time.perf_counter()
    for k in range(experiment.n_samples()):
        t = k * Ts
        u = controller.step(t, x)
        x = plant.integrate(t, x, u, Ts, experiment.substeps)
    return time.perf_counter() - started


def main() -> None:
    started = time.perf_counter()
    arm = fotsm.feng_two_link_arm()
    compile_seconds = time.perf_counter() - started
    print("two-link arm (Feng, Yu, Man 2002), Ts = 1e-3 s, T = 10 s: 10001 samples")
    print(f"  compiling the arm's dynamics (once per process)     {compile_seconds:7.2f} s")
    for name in CONTROLLERS:
        experiment = manipulator_experiment(name)
        started = time.perf_counter()
        fotsm.simulate(experiment)
        print(f"  first run of {name:<27} (cache load)  {time.perf_counter() - started:7.2f} s")
    print()
    print(f"  {'controller':<27} {'substeps':>8} {'engine loop':>12} {'simulate()':>12} {'ns/sample':>10}")
    for name in CONTROLLERS:
        for substeps in (1, 2, 4):
            experiment = manipulator_experiment(name, substeps=substeps)
            prepared = PreparedRun(experiment)
            prepared.execute()
            loop = best_of(prepared.execute)
            end_to_end = best_of(lambda e=experiment: fotsm.simulate(e), 10)
            n = experiment.n_samples()
            print(f"  {name:<27} {substeps:>8} {1e3 * loop:9.2f} ms {1e3 * end_to_end:9.2f} ms {1e9 * loop / n:10.0f}")
    experiment = manipulator_experiment()
    x, u, stages = experiment.x0.copy(), np.array([1.0, -2.0]), np.empty((5, 4))
    plant_alone(arm.advance, x, u, arm.params, 1e-3, 4, 1, stages)
    alone = best_of(lambda: plant_alone(arm.advance, experiment.x0.copy(), u, arm.params, 1e-3, 4, 10_001, stages))
    print(f"  the plant alone, 4 substeps (16 rhs calls a sample)  {1e3 * alone:9.2f} ms {1e9 * alone / 10_001:10.0f} ns/sample")
    prepared = PreparedRun(experiment)
    prepared.execute()
    engine = best_of(prepared.execute)
    python_seconds = python_loop(experiment)
    print(
        f"  Python loop of step() + integrate(), model free      {1e3 * python_seconds:9.2f} ms   ({python_seconds / engine:.0f} x the engine)"
    )


if __name__ == "__main__":
    main()

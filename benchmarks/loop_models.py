"""Benchmark of the loop models: the engine and the batch kernel with the sensor and actuator
models on, against the same loops with them off, measured side by side in one run.

On the paper's Case 2 (Ts = 1e-4, 10 s: 100,001 samples) and on the two-link manipulator
(Ts = 1e-3, 10 s), every model on at once: Gaussian noise on every state (Philox4x32-10 and
Box-Muller), quantization, a 2-sample measurement delay; computation delay, DAC quantization,
rate limit, saturation and lag on every input. Off and on runs alternate, best of REPEATS each,
so that the load of a shared machine falls on both alike. Goal: on / off within 1.2x.

Run: .venv/bin/python benchmarks/loop_models.py
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

import fotsm
from fotsm.simulation.batch import BatchRun
from fotsm.simulation.engine import PreparedRun
from fotsm.studies.manipulator import manipulator_experiment

REPEATS = 15
BATCH = 8


def every_model(experiment: fotsm.Experiment) -> fotsm.Experiment:
    """The experiment with every sensor and actuator model on."""
    n = experiment.plant.n_states
    return experiment.replace(
        sensor=fotsm.SensorModel(noise_std=1e-5, resolution=[2 * np.pi / 4096] * n, delay=2, seed=1),
        actuator=fotsm.ActuatorModel(u_max=1e3, rate_limit=1e6, resolution=1e-4, time_constant=1e-4, computation_delay=True),
    )


def alternating_best(off: Callable[[], object], on: Callable[[], object]) -> tuple[float, float]:
    """Best wall time of each, the two run in turn."""
    off(), on()  # compile or load from the cache
    best = [np.inf, np.inf]
    for _ in range(REPEATS):
        for i, function in enumerate((off, on)):
            started = time.perf_counter()
            function()
            best[i] = min(best[i], time.perf_counter() - started)
    return best[0], best[1]


def report(name: str, samples: int, off: float, on: float) -> None:
    print(
        f"  {name:<34} off {1e9 * off / samples:7.1f} ns/sample   on {1e9 * on / samples:7.1f} ns/sample"
        f"   on/off {on / off:5.2f} x   (goal <= 1.2 x)"
    )


def main() -> None:
    for title, experiment in (
        ("Case 2, Ts = 1e-4", fotsm.paper_case(2)),
        ("two-link arm, Ts = 1e-3", manipulator_experiment(T=10.0)),
    ):
        real = every_model(experiment)
        n = experiment.n_samples()
        print(f"{title}: {n} samples; {real.sensor.describe()}; {real.actuator.describe()}")
        engine_off, engine_on = PreparedRun(experiment), PreparedRun(real)
        report("engine (preallocated)", n, *alternating_best(engine_off.execute, engine_on.execute))
        starts = np.tile(experiment.x0, (BATCH, 1))
        batch_off, batch_on = BatchRun(experiment), BatchRun(real)
        report(
            f"batch kernel ({BATCH} trajectories)",
            n * BATCH,
            *alternating_best(
                lambda: batch_off.execute(starts),  # noqa: B023  (called within this iteration)
                lambda: batch_on.execute(starts),  # noqa: B023
            ),
        )


if __name__ == "__main__":
    main()

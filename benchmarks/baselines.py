"""Benchmark of every controller of `fotsm compare` on the paper's Case 2 plant (Ts = 1e-4,
T = 10 s: 100,001 samples), measured side by side in one run.

For each contender of the matched design: the compiled engine's loop into preallocated arrays
(best of 20), in ns per sample and as a ratio to the paper's model-free law; then the time of a
whole `fotsm compare --case 2` run and of a 25-point disturbance sweep, without the figures.

Run: .venv/bin/python benchmarks/baselines.py
"""

from __future__ import annotations

import time

from engine import best_of  # benchmarks/engine.py, beside this script

from fotsm.catalog.controllers import build_controller
from fotsm.catalog.paper import INITIAL_STATES
from fotsm.simulation.engine import PreparedRun
from fotsm.simulation.experiment import Experiment
from fotsm.studies.compare.design import comparison_plant, matched_design
from fotsm.studies.compare.disturbance_sweep import disturbance_sweep
from fotsm.studies.compare.run import compare

REPEATS = 20
TS = 1e-4


def main() -> None:
    plant = comparison_plant(2)
    timings = {}
    for contender in matched_design(2, plant).contenders:
        controller = build_controller(contender.kind, plant, TS, **contender.params)
        prepared = PreparedRun(Experiment(plant, controller, INITIAL_STATES[2], 10.0))
        prepared.execute()  # compile or load from the cache
        timings[contender.label] = (best_of(prepared.execute, REPEATS), prepared.t_out.size)
    reference = timings["model-free (paper)"][0]
    print(f"Case 2 plant, Ts = {TS:g} s, T = 10 s, compiled engine loop, best of {REPEATS}")
    for label, (seconds, n) in timings.items():
        print(
            f"  {label:<26} {1e3 * seconds:8.2f} ms  {1e9 * seconds / n:7.1f} ns/sample  {seconds / reference:5.2f} x model-free"
        )
    started = time.perf_counter()
    compare(2)
    print(f"  compare --case 2 (10 controllers, no figures)        {time.perf_counter() - started:6.2f} s")
    for Ts in (1e-4, 1e-3):
        started = time.perf_counter()
        disturbance_sweep(1, Ts=Ts)
        print(f"  disturbance sweep, case 1, 11 x 25 runs, Ts = {Ts:g}  {time.perf_counter() - started:6.2f} s")


if __name__ == "__main__":
    main()

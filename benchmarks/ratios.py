"""Every speed ratio of the paper's Case 2 (Ts = 1e-4, T = 10 s: 100,001 samples) in one run.

Side by side, with the loop models off and on (`loop_models.every_model`: every sensor and
actuator model at once):
- the plain C loop (benchmarks/c/case2_loop.c, gcc -O2 -march=native; models off only, it has none),
- the compiled engine into preallocated arrays (`PreparedRun.execute`),
- `fotsm.simulate()` end to end (checks, allocation and the result included),
- the batch kernel (`BatchRun.execute`), per trajectory, on BATCH trajectories (one block):
  exact (each row is simulate()'s trajectory) and fast (the laws' fast twins);
- the structure-of-arrays prototype of benchmarks/soa_case2.py (Case 2 written out by hand, a
  block of PROTOTYPE_BLOCK trajectories in lockstep; no loop models), per trajectory: what a fast
  batch kernel could reach, not a library path.

Each is timed REPEATS times, the candidates in turn (so that the load of a shared machine falls
on all alike), and the best is kept, both as wall time and as the CPU time of this thread
(the C loop: of its process), which leaves out the time the process waited for a core. The
ratios are to the C loop's time of one trajectory; the load average is printed before and after.

Run: .venv/bin/python benchmarks/ratios.py [--repeats N]
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import numpy as np
from engine import c_loop
from loop_models import every_model
from soa_case2 import FAST, run_block

import fotsm
from fotsm.simulation.batch import BatchRun
from fotsm.simulation.engine import PreparedRun

BATCH = 32
PROTOTYPE_BLOCK = 32


def best_times(candidates: dict[str, Callable[[], object]], repeats: int) -> dict[str, tuple[float, float]]:
    """Best (wall, CPU) seconds of each candidate, the candidates run in turn."""
    for function in candidates.values():
        function()  # compile or load from the cache
    best = {name: (np.inf, np.inf) for name in candidates}
    for _ in range(repeats):
        for name, function in candidates.items():
            wall, cpu = time.perf_counter(), time.thread_time()
            function()
            wall, cpu = time.perf_counter() - wall, time.thread_time() - cpu
            best[name] = (min(best[name][0], wall), min(best[name][1], cpu))
    return best


def candidates(experiment: fotsm.Experiment) -> dict[str, Callable[[], object]]:
    """The engine, simulate() and the batch kernel on `experiment`, by name."""
    prepared, exact, fast = PreparedRun(experiment), BatchRun(experiment), BatchRun(experiment, exact=False)
    starts = np.tile(experiment.x0, (BATCH, 1))
    return {
        "engine loop (preallocated)": prepared.execute,
        "simulate() end to end": lambda: fotsm.simulate(experiment),
        f"exact batch kernel, {BATCH} trajectories": lambda: exact.execute(starts),
        f"fast batch kernel, {BATCH} trajectories": lambda: fast.execute(starts),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    repeats = parser.parse_args().repeats
    experiment = fotsm.paper_case(2)
    n = experiment.n_samples()
    load_before = os.getloadavg()
    c_fields = c_loop(n, experiment.Ts, 2 * repeats)
    measured = {
        "off": best_times(candidates(experiment), repeats),
        "on": best_times(candidates(every_model(experiment)), repeats),
    }
    block = np.tile(experiment.x0, (PROTOTYPE_BLOCK, 1))
    prototype = best_times({"prototype": lambda: run_block(FAST, block, n, experiment.Ts)}, repeats)["prototype"]
    load_after = os.getloadavg()
    print(f"Case 2, Ts = {experiment.Ts:g} s, T = {experiment.T:g} s: {n} samples; best of {repeats}")
    print(
        f"load average (1, 5, 15 min) before {load_before[0]:.2f} {load_before[1]:.2f} {load_before[2]:.2f}, "
        f"after {load_after[0]:.2f} {load_after[1]:.2f} {load_after[2]:.2f} on {os.cpu_count()} cores"
    )
    if c_fields is None:
        print("no C compiler: no C reference")
        c_wall = c_cpu = float("nan")
    else:
        c_wall, c_cpu = c_fields[0], c_fields[4]
    print(f"  {'':<40} {'models':>6} {'wall ns/sample':>15} {'CPU ns/sample':>14} {'wall / C':>9} {'CPU / C':>8}")
    print(
        f"  {'plain C loop (gcc -O2 -march=native)':<40} {'off':>6} {1e9 * c_wall / n:15.1f} {1e9 * c_cpu / n:14.1f} {1:9.2f} {1:8.2f}"
    )
    for name in measured["off"]:
        for models, table in measured.items():
            trajectories = BATCH if "batch" in name else 1
            wall, cpu = (seconds / trajectories for seconds in table[name])
            print(
                f"  {name:<40} {models:>6} {1e9 * wall / n:15.1f} {1e9 * cpu / n:14.1f} {wall / c_wall:9.2f} {cpu / c_cpu:8.2f}"
            )
    wall, cpu = (seconds / PROTOTYPE_BLOCK for seconds in prototype)
    name = f"SoA prototype, {PROTOTYPE_BLOCK} trajectories"
    print(f"  {name:<40} {'off':>6} {1e9 * wall / n:15.1f} {1e9 * cpu / n:14.1f} {wall / c_wall:9.2f} {cpu / c_cpu:8.2f}")
    print("  (batch and prototype rows: per trajectory; C / row is the speed-up over the C loop per core)")


if __name__ == "__main__":
    main()

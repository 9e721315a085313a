"""Latency of one controller call from Python: fotsm's `step()` beside opensmc's `compute()`.

Each controller is called once per sample along the states of a closed-loop trajectory of the
paper's second-order plant (Case 2, Ts = 1e-3, 10 s: the branches a real loop takes), and
every call is timed with `time.perf_counter_ns`. Measured in one run:
- `step()` of every controller of `fotsm compare --case 2` (the paper's two laws and the
  baselines, with the comparison's gains) on the second-order plant, and of every joint-space
  controller of `fotsm run manipulator` on the two-link arm's trajectory;
- `opensmc.controllers.ClassicalSMC().compute(t, x, xref)` on the same two-state trajectory
  (s = c e + e', u = u_eq + k s + eta sgn(s)), when opensmc is installed (`pip install -e '.[bench]'`).

Run: .venv/bin/python benchmarks/step_latency.py [--calls 200000]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

import fotsm
from fotsm.catalog.controllers import build_controller
from fotsm.studies.compare.design import comparison_plant, matched_design
from fotsm.studies.manipulator import CONTROLLERS as MANIPULATOR_CONTROLLERS
from fotsm.studies.manipulator import manipulator_experiment


def trajectory(n_calls: int) -> tuple[np.ndarray, np.ndarray]:
    """Sample times and states of Case 2 at Ts = 1e-3, repeated to `n_calls` samples."""
    result = fotsm.simulate(fotsm.paper_case(2, Ts=1e-3))
    repeats = -(-n_calls // result.t.size)
    times = np.concatenate([result.t + 10.0 * r for r in range(repeats)])[:n_calls]
    states = np.ascontiguousarray(np.tile(result.x, (repeats, 1))[:n_calls])
    return times, states


def latencies(call: Callable[..., object], times: np.ndarray, states: np.ndarray, extra: tuple[object, ...] = ()) -> np.ndarray:
    """Nanoseconds of each `call(t, x, *extra)` along the trajectory, after 1000 warm-up calls.

    The argument tuples are made before the timed loop, so that it times the call alone.
    """
    arguments = [(t, x, *extra) for t, x in zip(times.tolist(), states, strict=True)]
    for k in range(1000):
        call(*arguments[k])
    clock = time.perf_counter_ns
    samples = np.empty(times.size)
    for k, args in enumerate(arguments):
        started = clock()
        call(*args)
        samples[k] = clock() - started
    return samples


def chain_controllers() -> list[tuple[str, fotsm.SampledController]]:
    """(name, controller) of every contender of `fotsm compare --case 2`, at Ts = 1e-3."""
    design = matched_design(2, comparison_plant(2))
    plant = comparison_plant(2)
    return [(c.label, build_controller(c.kind, plant, 1e-3, **c.params)) for c in design.contenders]


def arm_trajectory(n_calls: int) -> tuple[np.ndarray, np.ndarray]:
    """Sample times and states of the two-link arm under the model-free law, to `n_calls`."""
    result = fotsm.simulate(manipulator_experiment("decentralised-model-free"))
    repeats = -(-n_calls // result.t.size)
    times = np.concatenate([result.t + result.T * r for r in range(repeats)])[:n_calls]
    return times, np.ascontiguousarray(np.tile(result.x, (repeats, 1))[:n_calls])


def opensmc_call() -> tuple[str, Callable[[float, np.ndarray], object]] | None:
    """opensmc's ClassicalSMC.compute(t, x, xref) with its label, or None without opensmc."""
    try:
        import opensmc
        from opensmc.controllers import ClassicalSMC
    except ImportError:
        return None
    controller = ClassicalSMC()  # c = 10, k = 10, eta = 1.1, J = 1
    return f"opensmc {opensmc.__version__} ClassicalSMC.compute()", controller.compute


def row(name: str, samples: np.ndarray) -> str:
    median, p99 = np.percentile(samples, [50, 99]) / 1e3
    return f"  {name:<50} median {median:6.2f} us   p99 {p99:6.2f} us"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=200_000, help="timed calls per controller")
    n_calls = parser.parse_args().calls
    times, states = trajectory(n_calls)
    timer = latencies(lambda t, x: None, times, states)
    print(f"Latency of one call from Python, {n_calls} calls along Case 2's trajectory (Ts = 1e-3)")
    print(row("(the timer and loop alone)", timer))
    medians = {}
    for name, controller in chain_controllers():
        controller.reset()
        samples = latencies(controller.step, times, states)
        medians[name] = float(np.median(samples))
        print(row(f"fotsm {name} step()", samples))
    arm_times, arm_states = arm_trajectory(n_calls)
    for name in MANIPULATOR_CONTROLLERS:
        controller = manipulator_experiment(name).controller
        print(row(f"fotsm {name} (two-link) step()", latencies(controller.step, arm_times, arm_states)))
    reference = opensmc_call()
    if reference is None:
        print("  opensmc is not installed (pip install -e '.[bench]'): no reference measured")
        return
    label, compute = reference
    samples = latencies(compute, times, states, extra=(np.zeros(2),))  # xref = 0
    print(row(label, samples))
    for name, median in medians.items():
        print(f"  opensmc median / fotsm {name:<28} {np.median(samples) / median:6.2f} x")


if __name__ == "__main__":
    main()

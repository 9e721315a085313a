"""A controller in a real loop: `step()` at a fixed rate in wall-clock time.

The controller of the paper's Case 1 or 2 runs at 1 kHz (by default), paced by
`time.perf_counter`, against the paper's second-order plant, which stands in for the hardware:
at each tick the loop reads the state, calls `step()`, and "applies" u by integrating the plant
over one period with u held. It reports the deadline misses and the distribution of the
latency of `step()`, and shows how to warm the compiled code up before the loop starts (the
first call compiles the law or loads it from numba's cache: milliseconds to seconds, far over
any deadline).

Pacing. "spin" busy-waits for each tick: step() then runs on warm caches (about 1-3 us
median on a 2-core VM, against 0.8-1 us in a tight loop), but the loop needs a core of its own:
on an oversubscribed machine the scheduler preempts a spinning process for milliseconds, and
ticks are missed. "sleep" frees the core between ticks: the process wakes on cold caches (about
10-15 us median) but is preempted less. The plant runs in the loop's logical time (t_k = k Ts),
so the trajectory is the same whatever the misses; only the timing report changes. For a real
controller, give the loop a core (taskset, isolcpus) and a real-time priority (chrt -f).

Run: .venv/bin/python examples/real_loop.py [--case 2] [--rate 1000] [--seconds 5] [--pacing spin] [--plot latency.png]
"""

from __future__ import annotations

import argparse
import gc
import sys
import time
from dataclasses import dataclass

import numpy as np

import fotsm
from fotsm import _io

#: With "sleep" pacing, sleep until this long before each tick, then spin (`time.sleep`
#: overshoots by ~0.1 ms).
SPIN_MARGIN = 2e-4
PACINGS = ("spin", "sleep")


@dataclass(frozen=True)
class LoopReport:
    """What a real-time run measured: per-tick step() latency and start lateness, in seconds."""

    period: float
    latency: np.ndarray
    lateness: np.ndarray
    misses: int
    final_state: np.ndarray

    def summary(self) -> str:
        micro = 1e6
        median, p99 = np.percentile(self.latency, [50, 99]) * micro
        return "\n".join(
            [
                f"ticks                 {self.latency.size} at {1 / self.period:g} Hz",
                f"deadline misses       {self.misses} (a tick's work ending after the next tick)",
                f"step() latency        median {median:.2f} us   p99 {p99:.2f} us   max {self.latency.max() * micro:.2f} us",
                f"tick start lateness   median {np.median(self.lateness) * micro:.1f} us   max {self.lateness.max() * micro:.1f} us",
                f"final state           {np.array2string(self.final_state, precision=5)}",
            ]
        )


def warm_up(controller: fotsm.SampledController, plant: fotsm.Plant, x0: np.ndarray, samples: int = 200) -> float:
    """Run the loop's code off-line (compiling or loading it), then reset the controller.

    Returns the time of the first `step()` call: what the first tick would have cost cold.
    """
    x = x0.copy()
    started = time.perf_counter()
    controller.step(0.0, x)
    first_call = time.perf_counter() - started
    for k in range(1, samples):
        u = controller.step(k * controller.Ts, x)
        x = plant.integrate(k * controller.Ts, x, u, controller.Ts)
    controller.reset()
    return first_call


def wait_until(deadline: float, pacing: str) -> None:
    """Spin on perf_counter to the deadline; with "sleep" pacing, sleep through most of the wait first."""
    remaining = deadline - time.perf_counter()
    if pacing == "sleep" and remaining > SPIN_MARGIN:
        time.sleep(remaining - SPIN_MARGIN)
    while time.perf_counter() < deadline:
        pass


def run_real_time(
    controller: fotsm.SampledController, plant: fotsm.Plant, x0: np.ndarray, seconds: float, pacing: str = "spin"
) -> LoopReport:
    """Run `controller` against `plant` at its sample rate 1/Ts for `seconds` of wall-clock time.

    Ticks are scheduled on an absolute grid (start + k Ts), so lateness does not accumulate.
    "spin" pacing busy-waits for each tick (a real-time loop on a core of its own); "sleep"
    pacing frees the core between ticks, at a price: the process wakes on cold caches and
    late when the machine is busy (see the module's docstring). The garbage collector is
    paused: step() allocates nothing, and a collection would stall a tick for milliseconds.
    """
    period = controller.Ts
    n_ticks = max(1, round(seconds / period))
    latency, lateness = np.empty(n_ticks), np.empty(n_ticks)
    x = np.array(x0, dtype=np.float64)
    misses = 0
    clock = time.perf_counter
    gc.disable()
    try:
        start = clock() + 10 * period
        for k in range(n_ticks):
            tick = start + k * period
            wait_until(tick, pacing)
            began = clock()
            u = controller.step(k * period, x)  # the sensor read would be here; x is the plant's state
            ended = clock()
            x = plant.integrate(k * period, x, u, period)  # the actuator: u held over the period
            if clock() > tick + period:
                misses += 1
            latency[k] = ended - began
            lateness[k] = began - tick
    finally:
        gc.enable()
    return LoopReport(period, latency, lateness, misses, x)


def latency_figure(report: LoopReport, path: str, title: str) -> None:
    """A histogram of step() latency, with its median and p99 marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    micro = report.latency * 1e6
    figure, axes = plt.subplots(figsize=(6, 3.2), layout="constrained")
    axes.hist(micro, bins=np.geomspace(micro.min(), micro.max(), 60).tolist(), color="0.4")
    for quantile, style in ((50, "-"), (99, "--")):
        axes.axvline(np.percentile(micro, quantile), color="C3", linestyle=style, label=f"p{quantile}")
    axes.set(xscale="log", yscale="log", xlabel="step() latency [us]", ylabel="ticks", title=title)
    axes.legend()
    _io.save_figure(figure, path, dpi=150)
    plt.close(figure)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", type=int, default=2, choices=(1, 2), help="the paper's case: 1 model based, 2 model free")
    parser.add_argument("--rate", type=float, default=1000.0, help="loop rate in Hz (the controller's 1/Ts)")
    parser.add_argument("--seconds", type=float, default=5.0, help="wall-clock duration")
    parser.add_argument("--pacing", default="spin", choices=PACINGS, help="busy-wait for each tick, or sleep first")
    parser.add_argument("--plot", help="write a latency histogram to this PNG")
    args = parser.parse_args(argv)
    if args.rate <= 0 or args.seconds <= 0:
        parser.error(f"--rate and --seconds must be > 0; got {args.rate:g} and {args.seconds:g}")
    experiment = fotsm.paper_case(args.case, Ts=1.0 / args.rate)
    controller, plant, x0 = experiment.controller, experiment.plant, experiment.x0

    first_call = warm_up(controller, plant, x0)
    print(f"warm-up: first step() call {first_call * 1e3:.1f} ms (compile or cache load), then reset", file=sys.stderr)
    report = run_real_time(controller, plant, x0, args.seconds, args.pacing)
    title = f"Case {args.case}: {type(controller).__name__} in a {args.rate:g} Hz wall-clock loop ({args.pacing} pacing)"
    print(title)
    print(report.summary())
    if args.plot:
        latency_figure(report, args.plot, title)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""For a real loop: step() allocates nothing per call, and the wall-clock example runs."""

import re
import subprocess
import sys
import tracemalloc
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import fotsm

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "real_loop.py"
#: What a loop of calls may hold at its peak beyond a loop of no-op calls: the float that
#: step() returns (24-32 bytes). The smallest NumPy array costs over 100 bytes.
RETURNED_FLOAT = 32


def traced_memory(call: Callable[[float], object], times: list[float]) -> tuple[int, int]:
    """(bytes still held after, peak bytes above the start) over `call(t)` for each t."""
    tracemalloc.start()
    try:
        base = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()
        for t in times:
            call(t)
        current, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return current - base, peak - base


def model_based_with_own_model() -> fotsm.SampledController:
    manifold = fotsm.FOTSMManifold([10, 7], 9 / 16)
    return fotsm.ModelBasedController(
        manifold, f=lambda t, x: -np.sin(x[0]), b=lambda t, x: 2.0 + np.cos(x[0]), k_eta=3.0, gamma=50.0, Ts=1e-3
    )


@pytest.mark.parametrize(
    "make",
    [
        lambda: fotsm.paper_case(1, Ts=1e-3).controller,
        lambda: fotsm.paper_case(2, Ts=1e-3).controller,
        model_based_with_own_model,
    ],
    ids=["model-based (Case 1)", "model-free (Case 2)", "model-based, compiled user model"],
)
def test_step_allocates_nothing_per_call(make: Callable[[], fotsm.SampledController]) -> None:
    controller = make()
    x = np.array([0.4, -0.3])
    times = (np.arange(20_000) * 1e-3).tolist()
    for t in times[:100]:
        controller.step(t, x)  # compiled (or loaded from the cache) before measuring
    held, peak = traced_memory(lambda t: controller.step(t, x), times)
    _, loop_alone = traced_memory(lambda t: None, times)
    assert held == 0
    assert peak - loop_alone <= RETURNED_FLOAT


def test_the_real_loop_example_runs_at_1_khz_and_reports_its_latency() -> None:
    run = subprocess.run(
        [sys.executable, str(EXAMPLE), "--case", "1", "--seconds", "0.3"], capture_output=True, text=True, check=True
    )
    assert "first step() call" in run.stderr
    assert re.search(r"ticks\s+300 at 1000 Hz", run.stdout)
    assert re.search(r"deadline misses\s+\d+", run.stdout)
    latency = re.search(r"step\(\) latency\s+median ([\d.]+) us\s+p99 ([\d.]+) us\s+max ([\d.]+) us", run.stdout)
    assert latency is not None
    median, p99, peak = map(float, latency.groups())
    assert 0 < median <= p99 <= peak

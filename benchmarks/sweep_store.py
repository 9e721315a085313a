"""Benchmark of a sweep's store at scale: peak memory and time per million rows.

The paper's Case 2 at Ts = 1e-3 with T = 0.01 s (11 samples a trajectory, so that writing and
summarising the rows dominates), x0 uniform in [-2, 2]^2, run one chunk at a time in this
process (as `fotsm sweep --workers 0`), at 1e5, 1e6 and 1e7 trajectories by default. Each size
runs in a new process, which reports:
- its peak resident memory (the kernel's rusage of that process);
- the seconds per million rows spent in the chunks (drawing the values, the batch kernel), in
  writing them (Parquet files and the manifest), and in the summary (counts, exact
  percentiles, heat map, histogram, worst cases, figures), and the whole;
- the size of the rows on disk.
Then a straight line fitted to peak memory against the number of rows, and its value at 1e8.

Run: .venv/bin/python benchmarks/sweep_store.py [--sizes 100000 1000000 10000000]
(the default sizes take a few minutes: 10 to 30 s per million rows).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
from sweep import sweep_file

from fotsm.studies.sweep.execution import InlineExecutor
from fotsm.studies.sweep.run import prepare_sweep, run_sweep
from fotsm.studies.sweep.study import ChunkResult

ROOT = Path(__file__).resolve().parent.parent


class TimedExecutor(InlineExecutor):
    """One chunk at a time in this process, timing the chunks themselves."""

    def __init__(self) -> None:
        self.seconds = 0.0

    def run(self, config_json: str, indices: Iterable[int]) -> Iterator[ChunkResult]:
        results = super().run(config_json, indices)
        while True:
            started = time.perf_counter()
            result = next(results, None)
            self.seconds += time.perf_counter() - started
            if result is None:
                return
            yield result


def child(source: Path, out: Path) -> None:
    """Run the sweep of `source` into `out`; print the timings as JSON."""
    sweep = prepare_sweep(source, out)
    executor = TimedExecutor()
    started = time.perf_counter()
    summary = run_sweep(sweep, executor)
    total = time.perf_counter() - started
    loop = summary["run"]["wall_time"]
    size = sum(path.stat().st_size for path in (out / "chunks").iterdir())
    print(
        json.dumps(
            {"chunks": executor.seconds, "store": loop - executor.seconds, "summary": total - loop, "total": total, "bytes": size}
        )
    )


def measure(folder: Path, n: int) -> dict[str, Any]:
    """Run one size in a new process: its timings and peak memory (bytes)."""
    source = sweep_file(folder, n, T=0.01, name=f"store_{n}")
    environment = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    process = subprocess.Popen(
        [sys.executable, __file__, "--child", str(source), str(folder / f"out_{n}")],
        env=environment,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert process.stdout is not None
    output = process.stdout.read()
    _, status, usage = os.wait4(process.pid, 0)
    process.returncode = os.waitstatus_to_exitcode(status)
    if process.returncode:
        raise SystemExit(f"the sweep of {n} trajectories failed ({process.returncode})")
    return {**json.loads(output), "peak": usage.ru_maxrss * 1024}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100_000, 1_000_000, 10_000_000])
    parser.add_argument("--child", nargs=2, type=Path, help=argparse.SUPPRESS)
    arguments = parser.parse_args()
    if arguments.child:
        child(*arguments.child)
        return
    print(
        f"Case 2 at Ts = 1e-3, T = 0.01 s (11 samples a trajectory), one chunk at a time; load average {os.getloadavg()[0]:.2f}"
    )
    print(
        f"  {'rows':>11} {'peak memory':>12} {'s per million rows:':>20} {'chunks':>7} {'store':>7} {'summary':>8} {'whole':>7} {'on disk':>10}"
    )
    sizes, peaks = [], []
    with tempfile.TemporaryDirectory() as scratch:
        for n in arguments.sizes:
            found = measure(Path(scratch), n)
            per = 1e6 / n
            print(
                f"  {n:>11,} {found['peak'] / 1e6:>9.0f} MB {'':>20} {found['chunks'] * per:>7.2f} {found['store'] * per:>7.2f} "
                f"{found['summary'] * per:>8.2f} {found['total'] * per:>7.2f} {found['bytes'] / 1e6:>7.0f} MB"
            )
            sizes.append(n)
            peaks.append(found["peak"])
    large = [(n, peak) for n, peak in zip(sizes, peaks, strict=True) if n >= 1_000_000]
    if len(large) > 1:  # below COLLECT rows a column is ranked whole: the counters start above it
        slope, intercept = np.polyfit(*zip(*large, strict=True), 1)
        print(
            f"  peak memory from 1e6 rows on, fitted as {intercept / 1e6:.0f} MB + {slope * 1e7 / 1e6:.1f} MB per 1e7 rows: "
            f"{(intercept + slope * 1e8) / 1e6:.0f} MB at 1e8 (goal <= 500 MB)"
        )
    print(f"  load average after {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()

"""Benchmark of tuning: examples/tune_case2.toml (300 scenarios of 5,001 samples per trial),
a fixed number of trials in this process and on a local Dask cluster of 2 workers.

Prints, measured side by side in one run:
- one candidate scored in this process (`TuneProblem.metrics`: all scenarios through the batch
  kernel), best of 5, and its samples per second;
- trials per second of the whole loop (ask, score, tell into SQLite) in this process;
- the same on 2 Dask workers, the cluster's start-up excluded (started and warmed first);
- the ratio of the two, and the CPU the workers got (on a shared machine the speed-up is
  bounded by the CPU the workers get);
- the load average of the machine before and after, since other work skews the timings.

Run: .venv/bin/python benchmarks/tune.py [--trials N]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from fotsm.studies.sweep.execution import DaskExecutor, InlineExecutor
from fotsm.studies.tune import prepare_tune
from fotsm.studies.tune.search import open_study, run_trials

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "tune_case2.toml"


def trials_per_second(executor: InlineExecutor | DaskExecutor, trials: int, folder: Path) -> tuple[float, float]:
    """Trials per second of `trials` trials into a new study in `folder`, and the CPU seconds
    the workers used (this process's for inline)."""
    prepared = prepare_tune(EXAMPLE, folder)
    study = open_study(prepared.problem, prepared.storage, prepared.study_name)
    with executor:
        cpu = _cpu(executor)
        started = time.perf_counter()
        run_trials(study, prepared.problem, executor, trials)
        elapsed = time.perf_counter() - started
        cpu = _cpu(executor) - cpu
    return trials / elapsed, cpu / elapsed


def _cpu(executor: InlineExecutor | DaskExecutor) -> float:
    if isinstance(executor, InlineExecutor):
        return time.process_time()
    return sum(executor.client.run(time.process_time).values())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=40)
    trials = parser.parse_args().trials
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as folder:
        prepared = prepare_tune(EXAMPLE, Path(folder) / "probe")
        problem = prepared.problem
        design = problem.space.midpoint()
        problem.metrics(design)
        best = min(_timed(lambda: problem.metrics(design)) for _ in range(5))
        samples = problem.n_scenarios * problem.study.batch.n_samples
        print(
            f"one candidate: {problem.n_scenarios} scenarios x {problem.study.batch.n_samples} samples in {best * 1e3:.1f} ms ({samples / best / 1e6:.2f} M samples/s)"
        )
        inline, inline_cores = trials_per_second(InlineExecutor(), trials, Path(folder) / "inline")
        print(f"in this process: {inline:.2f} trials/s ({inline_cores:.2f} cores used)")
        warm = DaskExecutor(workers=2)
        with warm:
            warm.client.run(lambda: None)
            dask, dask_cores = trials_per_second(warm, trials, Path(folder) / "dask")
        print(f"2 Dask workers: {dask:.2f} trials/s ({dask_cores:.2f} cores used), {dask / inline:.2f}x in this process")
    print(f"load average: {load_before:.2f} before, {os.getloadavg()[0]:.2f} after ({os.cpu_count()} cores)")


def _timed(function) -> float:  # type: ignore[no-untyped-def]
    started = time.perf_counter()
    function()
    return time.perf_counter() - started


if __name__ == "__main__":
    main()

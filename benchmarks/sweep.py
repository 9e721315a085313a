"""Benchmark of sweeps: the paper's Case 2 at Ts = 1e-3 over 10 s (10,001 samples a trajectory),
x0 uniform in [-2, 2]^2, 10,000 trajectories by default.

Prints, measured side by side in one run:
- the plain C loop of Case 2 (benchmarks/c/case2_loop.c, one trajectory, best of 30): the
  reference rate of samples per second on one core;
- the batch kernel on one core (`BatchRun.execute` on all trajectories at once);
- the whole sweep in this process (`fotsm sweep --workers 0`: sampling, kernel, result files,
  figures, worst cases);
- the whole sweep on a local Dask cluster of all cores, its start-up excluded (workers
  started and warmed first) and included (as `fotsm sweep` runs it);
- the kernel is timed as the best of two runs over all trajectories, and as the best of 30
  runs of 20 trajectories (as the C loop, best of 30: what one core does when it is free);
  the rest once;
- the single-trajectory engine in a Python loop (`simulate` and `summarize` per trajectory);
- the CPU time the Dask workers got over the warm run (cores used on average), and their
  trajectories per CPU-second: on a shared machine the speed-up is bounded by the CPU the
  workers get, and this shows whether they lose any to Dask;
- the load average of the machine before and after, since other work skews the timings.

Run: .venv/bin/python benchmarks/sweep.py [--trajectories N]
"""

from __future__ import annotations

import argparse
import logging
import os
import tempfile
import time
from pathlib import Path

import numpy as np
from engine import c_reference

import fotsm
from fotsm.simulation.batch import BatchRun
from fotsm.studies.sweep.execution import DaskExecutor, InlineExecutor
from fotsm.studies.sweep.run import prepare_sweep, run_sweep
from fotsm.studies.sweep.study import study_for

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "paper_case2.toml"
SWEEP_TABLE = """
[sweep]
trajectories = {n}
seed = 1
tolerance = 1e-3

[sweep.system.x0]
distribution = "uniform"
low = -2.0
high = 2.0
"""


def sweep_file(folder: Path, n: int) -> Path:
    """examples/paper_case2.toml at Ts = 1e-3 with a [sweep] of x0 uniform in [-2, 2]^2."""
    text = EXAMPLE.read_text().replace("Ts = 1e-4", "Ts = 1e-3") + SWEEP_TABLE.format(n=n)
    path = folder / "case2_sweep.toml"
    path.write_text(text)
    return path


def timed(function):  # type: ignore[no-untyped-def]
    started = time.perf_counter()
    value = function()
    return time.perf_counter() - started, value


def first(pair):  # type: ignore[no-untyped-def]
    return pair[0]


def python_loop(experiment: fotsm.Experiment, x0s: np.ndarray) -> int:
    """What a user would write without the batch kernel: simulate and measure each trajectory."""
    converged = 0
    for x0 in x0s:
        try:
            result = fotsm.simulate(experiment.replace(x0=x0))
        except fotsm.SimulationError:
            continue
        converged += np.isfinite(fotsm.metrics.summarize(result, (1e-3,)).convergence_time(1e-3))
    return converged


def dask_warm(folder: Path, n: int, workers: int) -> tuple[float, float, float, dict]:  # type: ignore[type-arg]
    """(seconds with the cluster started and warm, seconds including its start, the workers'
    CPU seconds over the warm run, summary)."""
    from distributed import Client, LocalCluster

    started = time.perf_counter()
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=logging.ERROR) as cluster:
        with Client(cluster, set_as_default=False) as client:
            sweep = prepare_sweep(sweep_file(folder, n), folder / "dask")
            client.run(lambda: study_for(sweep.study.config_json).batch.execute(np.zeros(2)))  # load the kernels
            cpu_before = client.run(time.process_time)
            warm_start = time.perf_counter()
            summary = run_sweep(sweep, DaskExecutor(scheduler=cluster.scheduler_address))
            finished = time.perf_counter()
            cpu = sum(client.run(time.process_time)[w] - cpu_before[w] for w in cpu_before)
    return finished - warm_start, finished - started, cpu, summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trajectories", type=int, default=10_000)
    n = parser.parse_args().trajectories
    cores = os.cpu_count() or 1
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        sweep = prepare_sweep(sweep_file(folder, n), folder / "inline")  # builds, checks, loads the kernels
        experiment = sweep.study.experiment
        samples = experiment.n_samples()
        x0s = np.random.default_rng(1).uniform(-2.0, 2.0, (n, 2))
        batch = BatchRun(experiment, tolerance=1e-3)
        batch.execute(x0s[:10])
        kernel_seconds, rows = min((timed(lambda: batch.execute(x0s)) for _ in range(2)), key=first)
        quiet = min(timed(lambda: batch.execute(x0s[i : i + 20]))[0] for i in range(0, 600, 20)) / 20
        inline_seconds, inline = timed(lambda: run_sweep(sweep, InlineExecutor()))
        dask_seconds, dask_total, dask_cpu, dask = dask_warm(folder, n, cores)
        loop_n = min(n, 10_000)
        loop_seconds, _ = timed(lambda: python_loop(experiment, x0s[:loop_n]))
        reference = c_reference(samples, experiment.Ts)
    load_after = os.getloadavg()

    def line(label: str, seconds: float, count: int) -> None:
        rate = count / seconds
        print(f"  {label:<44} {rate:10.0f} traj/s   {1e9 * seconds / (count * samples):7.1f} ns/sample")

    print(f"Case 2, Ts = {experiment.Ts:g} s, T = {experiment.T:g} s ({samples} samples), x0 uniform in [-2, 2]^2: {n} trajectories")
    print(f"  load average before {load_before[0]:.2f} / after {load_after[0]:.2f} on {cores} cores")
    if reference is not None:
        line("plain C loop, one core (one trajectory)", reference[0], 1)
    line("batch kernel, one core, best of 30 x 20 traj.", quiet, 1)
    line("batch kernel, one core", kernel_seconds, n)
    line("fotsm sweep --workers 0 (files, figures)", inline_seconds, n)
    line(f"fotsm sweep on Dask, {cores} workers, warm", dask_seconds, n)
    line(f"fotsm sweep on Dask, {cores} workers, with start", dask_total, n)
    line("simulate() + summarize() in a Python loop", loop_seconds, loop_n)
    if reference is not None:
        print(f"  batch kernel / C per core, both best of 30   {quiet / reference[0]:10.2f} x   (goal <= 1.5 x)")
        print(f"  batch kernel / C, all {n} trajectories    {kernel_seconds / n / reference[0]:10.2f} x   (under the machine's load)")
    print(f"  Dask ({cores} workers, warm) / sweep in this process  {inline_seconds / dask_seconds:6.2f} x faster   (the same work)")
    print(f"  Dask ({cores} workers, warm) / batch kernel, one core {kernel_seconds / dask_seconds:6.2f} x faster")
    print(f"  CPU the Dask workers got: {dask_cpu / dask_seconds:.2f} of {cores} cores (the rest went to other work on the machine);"
          f" trajectories per worker CPU-second {n / dask_cpu:.0f}, in this process {n / inline_seconds:.0f} per second")
    print(f"  batch kernel / Python loop                   {(loop_seconds / loop_n) / (kernel_seconds / n):10.1f} x faster")
    same = inline["converged"] == dask["converged"] == int(np.sum(np.isfinite(rows[:, 1]) & (rows[:, 0] == 0)))
    print(f"  converged within 1e-3: {inline['converged']} of {n} ({100 * inline['success_rate']:.1f}%), "
          f"{inline['diverged']} diverged; inline, Dask and the kernel agree: {same}")


if __name__ == "__main__":
    main()

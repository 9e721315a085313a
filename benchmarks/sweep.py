"""Benchmark of `fotsm sweep`: the paper's Case 2 at Ts = 1e-3 over 10 s (10,001 samples a
trajectory), x0 uniform in [-2, 2]^2, 10,000 trajectories by default.

Prints, measured side by side in one run:
- the plain C loop of Case 2 (benchmarks/c/case2_loop.c, one trajectory, best of 30): the
  reference; the goal is the whole command within 1.0x its time on one core for all the
  trajectories divided by the number of cores;
- the batch kernel on one core as `fotsm sweep` runs it (generated C where a compiler is), fast (its default) and exact (`--exact`),
  best of 30 runs of 32 trajectories (one block): the bound the command can reach;
- the whole command, `fotsm sweep FILE` (in a new process: start, import, checks, chunks on
  threads, Parquet, CSV export, figures, worst cases), with `--exact`, and `--workers 0` (one
  chunk at a time);
  its fixed cost: the same command at T = Ts (one sample a trajectory);
- the sweep in this process on threads against the same sweep on a local Dask cluster of as
  many processes, its start included (what `fotsm sweep` did before it ran threads);
- the CPU the command got (user + system over wall time) and the machine's load average, since
  other work on the machine skews the timings: on a loaded machine, the CPU seconds of the
  command (its fixed cost taken as serial, the rest spread over the cores) and of the kernel
  (thread CPU time, best of 30) against the C loop estimate the wall ratios on free cores,
  where the C loop's short best-of-30 runs catch free time slices.

Run: .venv/bin/python benchmarks/sweep.py [--trajectories N]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from engine import c_reference

from fotsm.simulation.batch import BatchRun
from fotsm.studies.sweep.execution import DaskExecutor, ThreadExecutor
from fotsm.studies.sweep.run import prepare_sweep, run_sweep

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "paper_case2.toml"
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


def sweep_file(folder: Path, n: int, T: float = 10.0, name: str = "case2_sweep") -> Path:
    """examples/paper_case2.toml at Ts = 1e-3 over T with a [sweep] of x0 uniform in [-2, 2]^2."""
    text = EXAMPLE.read_text().replace("Ts = 1e-4", "Ts = 1e-3").replace("T = 10.0", f"T = {T!r}")
    path = folder / f"{name}.toml"
    path.write_text(text + SWEEP_TABLE.format(n=n))
    return path


def command(*arguments: str) -> tuple[float, float, dict]:  # type: ignore[type-arg]
    """Run `fotsm ARGUMENTS --json` in a new process of this checkout: (wall seconds, CPU
    seconds, its summary)."""
    fotsm = Path(sys.executable).with_name("fotsm")
    environment = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    done = subprocess.run([str(fotsm), *arguments, "--json"], env=environment, check=True, capture_output=True, text=True)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, json.loads(done.stdout)


def timed(function, clock=time.perf_counter):  # type: ignore[no-untyped-def]
    started = clock()
    value = function()
    return clock() - started, value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trajectories", type=int, default=10_000)
    n = parser.parse_args().trajectories
    cores = os.cpu_count() or 1
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        source = sweep_file(folder, n)
        sweep = prepare_sweep(source, folder / "threads-here")  # builds, checks, loads the kernels
        experiment = sweep.study.experiment
        samples = experiment.n_samples()
        x0s = np.random.default_rng(1).uniform(-2.0, 2.0, (960, 2))
        blocks = [x0s[i : i + 32] for i in range(0, 960, 32)]
        kernels = {}
        for exact in (False, True):
            batch = BatchRun(experiment, tolerance=1e-3, exact=exact, loop="auto")  # as fotsm sweep runs it
            batch.execute(x0s[:10])
            kernels[exact] = (
                min(timed(lambda block=block, batch=batch: batch.execute(block))[0] for block in blocks) / 32,
                min(timed(lambda block=block, batch=batch: batch.execute(block), time.thread_time)[0] for block in blocks) / 32,
            )
        kernel, kernel_cpu = kernels[False]
        reference = c_reference(samples, experiment.Ts)
        fixed_wall, fixed_cpu, _ = command(
            "sweep", str(sweep_file(folder, n, T=experiment.Ts, name="fixed")), "--out", str(folder / "fixed")
        )
        threads_wall, threads_cpu, threads = command("sweep", str(source), "--out", str(folder / "threads"))
        exact_wall, exact_cpu, _ = command("sweep", str(source), "--exact", "--out", str(folder / "exact"))
        inline_wall, inline_cpu, inline = command("sweep", str(source), "--workers", "0", "--out", str(folder / "inline"))
        here_threads, _ = timed(lambda: run_sweep(sweep, ThreadExecutor(cores)))
        here_dask, dask = timed(lambda: run_sweep(prepare_sweep(source, folder / "dask-here"), DaskExecutor(workers=cores)))
        same = [(folder / name / "results.csv").read_bytes() for name in ("threads", "inline", "threads-here", "dask-here")]
    load_after = os.getloadavg()

    def line(label: str, seconds: float, count: int = n, cpu: float | None = None) -> None:
        used = "" if cpu is None else f"   CPU {cpu / seconds:4.2f} of {cores} cores"
        print(f"  {label:<52} {seconds:8.2f} s {1e9 * seconds / (count * samples):7.1f} ns/sample{used}")

    print(
        f"Case 2, Ts = {experiment.Ts:g} s, T = {experiment.T:g} s ({samples} samples), x0 uniform in [-2, 2]^2: {n} trajectories"
    )
    print(f"  load average before {load_before[0]:.2f} / after {load_after[0]:.2f} on {cores} cores")
    if reference is None:
        print("  (no C compiler: the C loop is not measured)")
    else:
        line("plain C loop, one core (one trajectory)", reference[0], 1)
    line("fast batch kernel, one core (best of 30 x 32 trajectories)", kernel, 1)
    line("the same, thread CPU time", kernel_cpu, 1)
    line("exact batch kernel, one core (best of 30 x 32)", kernels[True][0], 1)
    line("the same, thread CPU time", kernels[True][1], 1)
    line(f"fotsm sweep, whole command, {cores} threads", threads_wall, cpu=threads_cpu)
    line(f"fotsm sweep --exact, whole command, {cores} threads", exact_wall, cpu=exact_cpu)
    line("fotsm sweep --workers 0, whole command", inline_wall, cpu=inline_cpu)
    print(f"  {'fixed cost: the same command at T = Ts (start, checks, files)':<52} {fixed_wall:8.2f} s   CPU {fixed_cpu:.2f} s")
    line(f"run_sweep in this process, {cores} threads", here_threads)
    line(f"run_sweep on a local Dask cluster of {cores}, start included", here_dask)
    budget = None if reference is None else reference[0] * n / cores
    if budget is not None:
        print(f"  fotsm sweep / (C one core x {n} / {cores})              {threads_wall / budget:8.2f} x   (goal <= 1.0 x)")
        print(f"  fotsm sweep --workers 0 / (C one core x {n})          {inline_wall / (reference[0] * n):8.2f} x")
        print(f"  fotsm sweep --exact / (C one core x {n} / {cores})      {exact_wall / budget:8.2f} x")
        print(f"  fast batch kernel / C, per core                        {kernel / reference[0]:8.2f} x   (the command's bound)")
        print(f"  exact batch kernel / C, per core                       {kernels[True][0] / reference[0]:8.2f} x")
        free = fixed_cpu + (threads_cpu - fixed_cpu) / cores  # the fixed part serial, the rest spread over the cores
        print(
            f"  fotsm sweep on free cores, from its CPU seconds        {free / budget:8.2f} x   "
            f"({fixed_cpu:.1f} s fixed + {threads_cpu - fixed_cpu:.1f} s / {cores})"
        )
        print(f"  batch kernel CPU / C, per core                         {kernel_cpu / reference[0]:8.2f} x")
    print(
        f"  fotsm sweep / (batch kernel one core x {n} / {cores})     {threads_wall / (kernel * n / cores):8.2f} x   (1.0 = no overhead)"
    )
    print(f"  local Dask cluster / threads, both in this process      {here_dask / here_threads:8.2f} x")
    print(
        f"  converged within 1e-3: {threads['converged']} of {n}; the same rows (results.csv bytes) from the threads, one chunk at a time "
        f"and Dask: {all(rows == same[0] for rows in same)}; the same counts: {threads['converged'] == inline['converged'] == dask['converged']}"
    )


if __name__ == "__main__":
    main()

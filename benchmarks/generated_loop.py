"""The batch kernel generated as C (issue 20) against numba's batch kernel and the plain C loop, Case 2.

Side by side in one run, per trajectory-sample, on the paper's Case 2 (Ts = 1e-4, T = --T s),
a block of BATCH trajectories from the paper's x0:
- the plain C loop (benchmarks/c/case2_loop.c, gcc -O2 -march=native: one trajectory, no checks,
  no metrics; it stores t, x, u and s), run as its own process once per round,
- numba's batch kernel (`BatchRun`), exact and fast (the laws' fast twins),
- the generated C (`BatchRun(loop="c")`, `fotsm.simulation.generated_loop`), exact and fast
  twin: the same rows as numba's, bit for bit (checked here too);
- with --fast-math: the generated loop of the fast twins compiled with `-O3 -ffast-math`, with
  and without `-fno-finite-math-only` (not a library path: the rows differ in the last bits, and
  finite-math deletes the NaN checks);
- `fotsm.simulate()` end to end, one trajectory (it stores t, x, u and the logs, as the C loop
  stores t, x, u and s), on numba's engine and on the engine's loop generated as C
  (`simulate(loop="c")`: the same arrays, bit for bit, checked here).

Each is run REPEATS times, the candidates in turn, so that the load of the shared machine falls
on all alike; the best CPU time of each is kept (of this thread; the C loop's of its process),
and the wall time beside it. The ratios are to the C loop. Also printed: the cold generation
of the exact loop (transpiling, compiling into an empty cache) and the load average.

Run: .venv/bin/python benchmarks/generated_loop.py [--repeats N] [--T seconds] [--fast-math]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import fotsm
from fotsm.simulation import generated_loop
from fotsm.simulation.batch import BatchRun, batch_loop

HERE = Path(__file__).resolve().parent
BATCH = 32
FAST_MATH = {
    "generated C, -ffast-math": ("-std=c99", "-O3", "-march=native", "-ffast-math", "-fno-finite-math-only"),
    "generated C, finite-math too": ("-std=c99", "-O3", "-march=native", "-ffast-math"),
}


def c_loop_binary(folder: Path) -> Path | None:
    """benchmarks/c/case2_loop.c compiled as the other benchmarks do, or None without gcc."""
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        return None
    binary = folder / "case2_loop"
    subprocess.run([compiler, "-O2", "-march=native", "-o", str(binary), str(HERE / "c" / "case2_loop.c"), "-lm"], check=True)
    return binary


def run_c_loop(binary: Path, n: int, Ts: float) -> tuple[float, float]:
    """(wall, CPU) seconds of one run of the C loop, as it measures itself."""
    fields = subprocess.run([str(binary), str(n), repr(Ts), "1"], check=True, capture_output=True, text=True).stdout.split()
    return float(fields[0]), float(fields[4])


def cold_generation(experiment: fotsm.Experiment, starts: np.ndarray) -> generated_loop.Timing:
    """The exact loop generated and compiled in a new, empty cache (as a first run does)."""
    saved, registry = os.environ.get("FOTSM_CACHE_DIR"), generated_loop._GENERATED
    with tempfile.TemporaryDirectory() as cache:
        os.environ["FOTSM_CACHE_DIR"] = cache
        generated_loop._GENERATED = {}
        try:
            run = BatchRun(experiment, loop="c")
            run.execute(starts[:1])
            assert run.generated is not None
            return run.generated.loops[0].timing
        finally:
            generated_loop._GENERATED = registry
            if saved is None:
                del os.environ["FOTSM_CACHE_DIR"]
            else:
                os.environ["FOTSM_CACHE_DIR"] = saved


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--T", type=float, default=2.0, help="horizon in seconds (the paper's is 10)")
    parser.add_argument("--fast-math", action="store_true", help="also the fast twins' loop under -ffast-math")
    arguments = parser.parse_args()
    experiment = fotsm.paper_case(2).replace(T=arguments.T)
    n = experiment.n_samples()
    starts = np.tile(experiment.x0, (BATCH, 1))
    load_before = os.getloadavg()
    timing = cold_generation(experiment, starts)
    runs = {
        "numba batch, exact": BatchRun(experiment),
        "numba batch, fast": BatchRun(experiment, exact=False),
        "generated C, exact": BatchRun(experiment, loop="c"),
        "generated C, fast twins": BatchRun(experiment, exact=False, loop="c"),
    }
    for name, flags in FAST_MATH.items() if arguments.fast_math else ():
        runs[name] = BatchRun(experiment, exact=False, loop="c")
        runs[name].generated = runs[name].loop = generated_loop.GeneratedLoops(batch_loop, generated_loop.BATCH, flags)
    candidates: dict[str, Callable[[], object]] = {name: (lambda r=run: r.execute(starts)) for name, run in runs.items()}
    rows = {name: function() for name, function in candidates.items()}  # compile, or load from the caches
    simulated = {loop: fotsm.simulate(experiment, loop=loop) for loop in ("numba", "c")}
    assert all(
        np.array_equal(getattr(simulated["numba"], name).view(np.uint64), getattr(simulated["c"], name).view(np.uint64))
        for name in ("t", "x", "inputs", "logs")
    ), "simulate(): the arrays differ"
    one = {"simulate(), numba": "numba", "simulate(), generated C": "c"}
    candidates |= {name: (lambda loop=loop: fotsm.simulate(experiment, loop=loop)) for name, loop in one.items()}
    for flavour in ("exact", "fast"):
        numba_rows = rows[f"numba batch, {flavour}"]
        c_rows = rows["generated C, exact" if flavour == "exact" else "generated C, fast twins"]
        assert np.array_equal(numba_rows.view(np.uint64), c_rows.view(np.uint64)), f"{flavour}: the rows differ"
    best = {name: (np.inf, np.inf) for name in ["plain C loop", *candidates]}
    with tempfile.TemporaryDirectory() as folder:
        binary = c_loop_binary(Path(folder))
        for _ in range(arguments.repeats):
            if binary is not None:
                wall, cpu = run_c_loop(binary, n, experiment.Ts)
                best["plain C loop"] = (min(best["plain C loop"][0], wall), min(best["plain C loop"][1], cpu))
            for name, function in candidates.items():
                wall, cpu = time.perf_counter(), time.thread_time()
                function()
                wall, cpu = time.perf_counter() - wall, time.thread_time() - cpu
                size = 1 if name in one else BATCH
                best[name] = (min(best[name][0], wall / size), min(best[name][1], cpu / size))
    load_after = os.getloadavg()
    print(
        f"Case 2, Ts = {experiment.Ts:g} s, T = {experiment.T:g} s: {n} samples; {BATCH} trajectories a batch; best of {arguments.repeats}"
    )
    print(
        f"load average (1, 5, 15 min) before {load_before[0]:.2f} {load_before[1]:.2f} {load_before[2]:.2f}, "
        f"after {load_after[0]:.2f} {load_after[1]:.2f} {load_after[2]:.2f} on {os.cpu_count()} cores"
    )
    print(f"cold generation of the exact loop: transpile {timing.transpile:.2f} s, compile {timing.compile:.2f} s (wall)")
    print("rows of the generated C = numba's, bit for bit: exact and fast twins; simulate()'s arrays too")
    c_cpu = best["plain C loop"][1]
    print(f"  {'':<28} {'wall ns/sample':>15} {'CPU ns/sample':>14} {'CPU / C':>8} {'C / CPU':>8}")
    for name, (wall, cpu) in best.items():
        print(f"  {name:<28} {1e9 * wall / n:15.1f} {1e9 * cpu / n:14.1f} {cpu / c_cpu:8.2f} {c_cpu / cpu:8.2f}")
    print("  (batch rows per trajectory-sample, simulate() per sample; C / CPU > 1: faster than the plain C loop per core)")


if __name__ == "__main__":
    main()

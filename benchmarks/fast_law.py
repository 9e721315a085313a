"""ns per call of the exact control laws and of their fast twins (`fotsm.kernels.flavour`), side by side.

Each law of the paper's Case 2 design (`fotsm compare --case 2`: the model-free law of the
paper, the model-based law, and the NTSM and super-twisting baselines) is called from a numba
loop through the engine's function type `LAW_TYPE`, as the batch kernel calls it, along the
inputs z of a closed-loop run of Case 2 (`simulate()`, Ts = 1e-4, 100,001 samples: the
branches a real loop takes), with its state reset before each run. The exact law and its twin
are timed in turn, best of N runs, in CPU time (`time.thread_time()`: the time this thread
ran, not the time it waited for a core on a shared machine). It also prints the largest
relative difference of u between the two along the run (from the same z, each with its own
state: W adapts from slightly different features in the twin).

With `--primitives` it prints instead the ns per call of the two fast primitives beside their
exact kernels, from a numba loop over random inputs: sig^a(v) (a read from an array, as the
laws read it) and the features of `RBFNetwork.evenly_spaced(3, l)` for several l.

With `--compile-times` it prints instead how long each law and its twin take to compile for
`LAW_SIGNATURE` with numba's cache empty (a fresh `NUMBA_CACHE_DIR`, in a new process) and to
load from that cache (in another new process), in wall time.

Run: .venv/bin/python benchmarks/fast_law.py [--repeats 30] [--primitives | --compile-times]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

import fotsm
from fotsm.catalog.controllers import build_controller
from fotsm.controllers.base import LawParts
from fotsm.kernels.flavour import fast_twin
from fotsm.kernels.jit import F8, LAW_SIGNATURE, LAW_TYPE, MATRIX, VECTOR, compiled, kernel
from fotsm.kernels.power import sig_power, sig_power_fast
from fotsm.networks.rbf import RBFNetwork, gaussian_features, gaussian_features_fast
from fotsm.studies.compare.design import comparison_plant, matched_design

LABELS = ("model-free (paper)", "model-based (paper)", "ntsm", "super-twisting")


@compiled(F8(LAW_TYPE, VECTOR, MATRIX, VECTOR, VECTOR, VECTOR, VECTOR, VECTOR, MATRIX))
def drive(law, times, zs, params, state, work, u, log, controls):  # type: ignore[no-untyped-def]
    """Call `law` at every sample (t_k, z_k), writing u_k into `controls`; returns the sum of
    the statuses (0 when every call succeeded)."""
    statuses = 0.0
    for k in range(times.size):
        statuses += law(times[k], zs[k], params, state, work, u, log)
        for j in range(u.size):
            controls[k, j] = u[j]
    return statuses


@kernel
def powers(power, values, exponents):  # type: ignore[no-untyped-def]
    """The sum of power(v, a) over `values`, a = exponents[0]."""
    total = 0.0
    for v in values:
        total += power(v, exponents[0])
    return total


@kernel
def features(kernel, ys, centres, inv_two_width_sq, phi):  # type: ignore[no-untyped-def]
    """The sum of the middle feature of kernel(y) over the rows y of `ys`."""
    total = 0.0
    for k in range(ys.shape[0]):
        kernel(ys[k], centres, inv_two_width_sq, phi)
        total += phi[phi.size // 2]
    return total


def best_ns(call: object, calls: int, repeats: int, *args: object) -> float:
    """The best CPU time of `call(*args)` over `repeats` runs, in ns per one of its `calls`."""
    call(*args)  # type: ignore[operator]
    best = np.inf
    for _ in range(repeats):
        started = time.thread_time()
        call(*args)  # type: ignore[operator]
        best = min(best, time.thread_time() - started)
    return 1e9 * best / calls


def print_primitives(repeats: int, calls: int = 100_000) -> None:
    """ns per call of each fast primitive beside its exact kernel."""
    rng = np.random.default_rng(0)
    values = rng.uniform(-2.0, 2.0, calls)
    print(f"{'primitive':36s} {'exact ns':>9s} {'fast ns':>8s} {'exact/fast':>11s}")
    for a in (9 / 16, 0.5):
        exact, fast = (best_ns(powers, calls, repeats, power, values, np.array([a])) for power in (sig_power, sig_power_fast))
        print(f"{f'sig^a(v), a = {a:g}':36s} {exact:9.1f} {fast:8.1f} {exact / fast:11.2f}")
    ys = rng.uniform(-2.0, 2.0, (calls, 3))
    for nodes in (3, 5, 9, 15, 25):
        centres, inv_two_width_sq = RBFNetwork.evenly_spaced(3, nodes).packed()
        phi = np.empty(nodes)
        exact, fast = (
            best_ns(features, calls, repeats, kernel, ys, centres, inv_two_width_sq, phi)
            for kernel in (gaussian_features, gaussian_features_fast)
        )
        print(f"{f'phi(y), {nodes} nodes on a line, dim 3':36s} {exact:9.1f} {fast:8.1f} {exact / fast:11.2f}")


def inputs(parts: LawParts, times: np.ndarray, states: np.ndarray) -> np.ndarray:
    """z_k of the law at every sample: the state, followed by what its `prepare` knows."""
    if parts.prepare is None:
        return np.ascontiguousarray(states)
    zs = np.empty((times.size, parts.z_size))
    for k in range(times.size):
        parts.prepare(times[k], states[k], parts.prepare_params, zs[k])
    return zs


def timed_run(law: object, parts: LawParts, times: np.ndarray, zs: np.ndarray) -> tuple[float, np.ndarray]:
    """CPU seconds of one run of `law` along zs from its initial state, and the u it gave."""
    state, work = parts.initial_state.copy(), np.zeros(parts.work_size)
    u, log = np.zeros(parts.n_inputs), np.zeros(len(parts.log_names))
    controls = np.empty((times.size, parts.n_inputs))
    started = time.thread_time()
    statuses = drive(law, times, zs, parts.params, state, work, u, log, controls)
    elapsed = time.thread_time() - started
    if statuses != 0.0:
        raise RuntimeError("a law returned an error status along the run")
    return elapsed, controls


def case2_laws(Ts: float) -> dict[str, LawParts]:
    """The law parts of each of `LABELS` in the Case 2 design, at sample period Ts."""
    plant = comparison_plant(2)
    contenders = {c.label: c for c in matched_design(2, plant).contenders}
    return {
        label: build_controller(contenders[label].kind, plant, Ts, **contenders[label].params).law_parts() for label in LABELS
    }


def compile_times() -> dict[str, list[float]]:
    """Seconds to compile (or load) each law of `case2_laws` and then its twin, in this process."""
    times = {}
    for label, parts in case2_laws(1e-4).items():
        times[label] = []
        for law in (parts.law, fast_twin(parts.law)):
            started = time.perf_counter()
            law.compile(LAW_SIGNATURE)
            times[label].append(time.perf_counter() - started)
    return times


def print_compile_times() -> None:
    """Cold compile times (empty cache), then warm load times, each in a fresh process."""
    with tempfile.TemporaryDirectory() as cache:
        environment = {**os.environ, "NUMBA_CACHE_DIR": cache}
        command = [sys.executable, __file__, "--compile-times", "--in-process"]
        runs = [
            json.loads(subprocess.run(command, env=environment, capture_output=True, text=True, check=True).stdout)
            for _ in range(2)
        ]
    print(f"{'law':22s} {'exact cold s':>12s} {'fast cold s':>12s} {'exact warm s':>13s} {'fast warm s':>12s}")
    for label in LABELS:
        (exact_cold, fast_cold), (exact_warm, fast_warm) = runs[0][label], runs[1][label]
        print(f"{label:22s} {exact_cold:12.2f} {fast_cold:12.2f} {exact_warm:13.3f} {fast_warm:12.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30, help="runs of each law (best of them)")
    parser.add_argument("--primitives", action="store_true", help="the fast primitives' ns per call instead")
    parser.add_argument("--compile-times", action="store_true", help="compile and load times instead")
    parser.add_argument("--in-process", action="store_true", help=argparse.SUPPRESS)
    arguments = parser.parse_args()
    if arguments.compile_times and arguments.in_process:
        print(json.dumps(compile_times()))
        return
    if arguments.compile_times:
        print_compile_times()
        return
    repeats = arguments.repeats
    if arguments.primitives:
        print_primitives(repeats)
        return
    experiment = fotsm.paper_case(2)
    run = fotsm.simulate(experiment)
    times, states = np.ascontiguousarray(run.t), np.ascontiguousarray(run.x)
    print(f"Case 2, Ts = {experiment.Ts:g}, {times.size} samples per run, best of {repeats} (CPU time)")
    print(f"{'law':22s} {'exact ns/call':>14s} {'fast ns/call':>13s} {'exact/fast':>11s} {'max rel. du':>12s}")
    for label, parts in case2_laws(experiment.Ts).items():
        twin = fast_twin(parts.law)
        zs = inputs(parts, times, states)
        best = {"exact": np.inf, "fast": np.inf}
        controls = {}
        for _ in range(repeats):
            for name, law in (("exact", parts.law), ("fast", twin)):
                elapsed, controls[name] = timed_run(law, parts, times, zs)
                best[name] = min(best[name], elapsed)
        exact_ns, fast_ns = (1e9 * best[name] / times.size for name in ("exact", "fast"))
        scale = np.maximum(np.abs(controls["exact"]), 1e-300)
        difference = float(np.max(np.abs(controls["fast"] - controls["exact"]) / scale))
        print(f"{label:22s} {exact_ns:14.1f} {fast_ns:13.1f} {exact_ns / fast_ns:11.2f} {difference:12.1e}")


if __name__ == "__main__":
    main()

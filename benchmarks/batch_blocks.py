"""What each step of the batch kernel buys on the paper's Case 2, side by side in one run.

Case 2 at Ts = 1e-3 s over 10 s (10,001 samples), 64 trajectories from x0 uniform in
[-1, 1]^2, for the paper's plant (`fotsm.paper_case(2)`, a `SinusoidallyDisturbedChain`) and
for the same plant written as an experiment file (`examples/paper_case2.toml`, an
`ExpressionSystem`); CPU ns per trajectory-sample, best of REPEATS, the variants in turn:
- exact, one trajectory at a time (a block of 1, each row moved by the plant's `advance`);
- exact, a block of 32, each row moved by `advance` (the disturbance computed per row);
- exact, a block of 32 sharing the disturbance (`Plant.shared_advance`): the default;
- fast (`exact=False`, the laws' fast twins), a block of 32 sharing the disturbance;
and the plain C loop of benchmarks/c/case2_loop.c on one trajectory, for the ratio.

Run: .venv/bin/python benchmarks/batch_blocks.py [--repeats N]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from engine import c_loop

import fotsm
from fotsm.files.experiment_file import build_experiment, read_experiment_file
from fotsm.simulation.batch import BatchRun
from fotsm.systems.base import no_shared_advance

TS = 1e-3
EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "paper_case2.toml"


def variants(experiment: fotsm.Experiment) -> dict[str, BatchRun]:
    """The four batch runs, by name."""
    alone, per_row = BatchRun(experiment, block=1), BatchRun(experiment)
    alone.shared_advance = per_row.shared_advance = no_shared_advance()  # move each row by `advance`
    return {
        "exact, one trajectory at a time": alone,
        "exact, block of 32, disturbance per row": per_row,
        "exact, block of 32, shared disturbance": BatchRun(experiment),
        "fast, block of 32, shared disturbance": BatchRun(experiment, exact=False),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    repeats = parser.parse_args().repeats
    experiments = {
        "fotsm.paper_case(2)": fotsm.paper_case(2, Ts=TS),
        "examples/paper_case2.toml": build_experiment(read_experiment_file(EXAMPLE).config, "case 2"),
    }
    x0s = np.random.default_rng(1).uniform(-1.0, 1.0, (64, 2))
    n = next(iter(experiments.values())).n_samples()
    c_fields = c_loop(n, TS, 30)
    c_cpu = np.nan if c_fields is None else c_fields[4] / n
    print(f"Case 2, Ts = {TS:g} s, {n} samples, 64 trajectories; CPU ns per trajectory-sample, best of {repeats}")
    print(f"  plain C loop (one trajectory)                         {1e9 * c_cpu:6.1f}")
    for label, experiment in experiments.items():
        runs = variants(experiment.replace(controller=experiment.controller.with_sample_period(TS)))
        for run in runs.values():
            run.execute(x0s[:2])  # compile or load
        best = dict.fromkeys(runs, np.inf)
        for _ in range(repeats):
            for name, run in runs.items():
                started = time.thread_time()
                run.execute(x0s)
                best[name] = min(best[name], time.thread_time() - started)
        print(f"  {label}:")
        for name, seconds in best.items():
            per_sample = seconds / (64 * n)
            print(f"    {name:<48} {1e9 * per_sample:6.1f}   {per_sample / c_cpu:5.2f} x C")


if __name__ == "__main__":
    main()

"""Benchmark of recording a sweep's finished chunks: the store's time per chunk, at 10 chunks
and at 10,000 chunks, so that a cost that grows with the number of chunks done shows.

The paper's Case 2 at Ts = 1e-3 with T = 0.01 s and one trajectory per chunk, so that the
chunks themselves are cheap; the chunks are run first (not timed), then each is handed to
`ResultStore.write_chunk` (its Parquet file, then its record), timed one by one. Prints, for
each number of chunks, the mean time per chunk over all of them and over the last tenth (the
chunks recorded when most are done), and the ratio of the two sizes' means.

Run: .venv/bin/python benchmarks/sweep_chunks.py [--chunks 10 10000]
(about 20 s with the journal; minutes with a manifest rewritten per chunk).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np
from sweep import sweep_file

from fotsm.studies.sweep.run import prepare_sweep


def seconds_per_chunk(folder: Path, n: int) -> np.ndarray:
    """The time `write_chunk` took for each chunk of a sweep of `n` one-trajectory chunks."""
    source = sweep_file(folder, n, T=0.01, name=f"chunks_{n}")
    source.write_text(source.read_text().replace("seed = 1", "seed = 1\nchunk_size = 1"))
    sweep = prepare_sweep(source, folder / f"out_{n}")
    store, study = sweep.store, sweep.study
    results = [study.run_chunk(index) for index in range(study.n_chunks)]
    store.begin(source)
    times = np.empty(len(results))
    for k, result in enumerate(results):
        started = time.perf_counter()
        store.write_chunk(result)
        times[k] = time.perf_counter() - started
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--chunks", type=int, nargs="+", default=[10, 10_000])
    sizes = parser.parse_args().chunks
    print(f"recording a finished chunk (Parquet file + record), one trajectory per chunk; load {os.getloadavg()[0]:.2f}")
    print(f"  {'chunks':>8} {'ms per chunk':>13} {'last tenth':>11}")
    means = []
    with tempfile.TemporaryDirectory() as scratch:
        (Path(scratch) / "warm-up").mkdir()
        seconds_per_chunk(Path(scratch) / "warm-up", 3)  # pyarrow's first write, the kernel's first call
        for n in sizes:
            times = seconds_per_chunk(Path(scratch), n)
            tail = times[-max(1, n // 10) :]
            means.append(times.mean())
            print(f"  {n:>8,} {1e3 * times.mean():>13.3f} {1e3 * tail.mean():>11.3f}")
    print(f"  mean per chunk at {sizes[-1]:,} / at {sizes[0]:,} chunks: {means[-1] / means[0]:.2f}")
    print(f"  load after {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()

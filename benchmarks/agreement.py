"""The fast batch kernel against the exact one: the agreement of their rows on N trajectories.

Case 2 at Ts = 1e-3 s (T = 10 s), x0 uniform in [-2, 2]^2, seed 7: each trajectory run by the
exact kernel (`BatchRun(exact=True)`, rows equal to `simulate()`), by the fast kernel
(`exact=False`, the laws' fast twins), and by the exact kernel again with every x0 moved by one
ulp. For both pairs (fast against exact; exact from x0 one ulp away against exact) it prints
the share of trajectories whose status agrees, whose t_conv agrees within one sample, and
whose residual band agrees within 10%, and it lists the t_conv disagreements of the fast
kernel. The second pair is the yardstick of the first: the band of a sliding run is a peak of
its discrete chattering, which the last bit of x0 already moves.

Run: .venv/bin/python benchmarks/agreement.py [--trajectories 10000]
"""

from __future__ import annotations

import argparse

import numpy as np

import fotsm
from fotsm.kernels.status import Status
from fotsm.simulation.batch import BAND, STATUS, T_CONV, BatchRun


def agreement(first: np.ndarray, second: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per row: same status; t_conv within one sample (or both not reached); band within 10%."""
    same_status = first[:, STATUS] == second[:, STATUS]
    both_inf = np.isinf(first[:, T_CONV]) & np.isinf(second[:, T_CONV])
    same_time = both_inf | (np.abs(first[:, T_CONV] - second[:, T_CONV]) <= 1.000001 * Ts)
    both_band_inf = np.isinf(first[:, BAND]) & np.isinf(second[:, BAND])
    same_band = both_band_inf | (np.abs(first[:, BAND] - second[:, BAND]) <= 0.1 * np.abs(second[:, BAND]))
    return same_status, same_time, same_band


def describe(row: np.ndarray) -> str:
    t_conv = "not reached" if np.isinf(row[T_CONV]) else f"{row[T_CONV]:.3f} s"
    return f"{Status(int(row[STATUS])).name}, t_conv {t_conv}, band {row[BAND]:.3g}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trajectories", type=int, default=10_000)
    count = parser.parse_args().trajectories
    Ts = 1e-3
    experiment = fotsm.paper_case(2, Ts=Ts)
    x0s = np.random.default_rng(7).uniform(-2.0, 2.0, (count, 2))
    exact_run, fast_run = BatchRun(experiment), BatchRun(experiment, exact=False)
    exact, fast, moved = exact_run.execute(x0s), fast_run.execute(x0s), exact_run.execute(np.nextafter(x0s, np.inf))
    print(f"Case 2, Ts = {Ts:g} s, {count} trajectories: status same / t_conv within one sample / band within 10%")
    for name, rows in (("fast kernel vs exact", fast), ("exact from x0 one ulp away vs exact", moved)):
        shares = [float(np.mean(flags)) for flags in agreement(rows, exact, Ts)]
        print(f"  {name:<38} {shares[0]:.4f} / {shares[1]:.4f} / {shares[2]:.4f}")
    _, same_time, same_band = agreement(fast, exact, Ts)
    for j in np.flatnonzero(~same_time)[:20]:
        print(
            f"  t_conv differs, x0 = ({x0s[j, 0]:+.6f}, {x0s[j, 1]:+.6f}): exact {describe(exact[j])}; fast {describe(fast[j])}"
        )
    differing = np.flatnonzero(~same_band)
    if differing.size:
        ratio = fast[differing, BAND] / exact[differing, BAND]
        print(
            f"  band differs by more than 10% in {differing.size} trajectories: fast / exact from {ratio.min():.3g} to "
            f"{ratio.max():.3g}; exact band there {exact[differing, BAND].min():.3g} to {exact[differing, BAND].max():.3g} "
            f"(all trajectories: {exact[:, BAND].min():.3g} to {exact[:, BAND].max():.3g}, median {np.median(exact[:, BAND]):.3g})"
        )


if __name__ == "__main__":
    main()

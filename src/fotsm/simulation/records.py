"""What the loop's log writes: every sample stored (the engine), or the metrics online (the batch).

The loop (`fotsm.simulation.loop`) logs each sample after its control (`note`), and finishes
each trajectory at the end of its block (`finish`); its recorder does both in one of two ways:

- **stored** (`simulate`): t, x, the input the plant received and the law's logs at every
  sample (`store_sample`); a run that stopped has its stop sample filled like any other
  (`store_stop`), so that nothing in a result is uninitialised memory;
- **tallied** (the batch kernel): nothing per sample, but what the metrics need, by the
  per-sample updates of `fotsm.metrics.online` that the array functions of `fotsm.metrics` run
  over a stored run (`tally_sample`), and at the end the trajectory's row of `METRICS`
  (`tally_metrics`): the very floats `fotsm.metrics.summarize` gives for the stored run, its
  filled stop sample included.
"""

from __future__ import annotations

import numpy as np
from numba import types

from fotsm.kernels.jit import F8, MATRIX, VECTOR, kernel
from fotsm.kernels.status import OK
from fotsm.metrics.online import (
    NOT_REACHED,
    NOT_REACHED_SAMPLE,
    note_input,
    note_outside,
    note_tail_peak,
    per_second,
    settled_sample,
)
from fotsm.metrics.tracking import error_magnitude

#: The columns of a batch's metrics (`BatchRun.execute`).
METRICS = ("status", "t_conv", "residual_band", "chattering", "max_abs_u", "t_end", "energy")
STATUS, T_CONV, BAND, CHATTERING, MAX_U, T_END, ENERGY = range(len(METRICS))
#: What the metrics keep of a trajectory while it runs (`fotsm.metrics.online`), a row per
#: trajectory: the last sample outside the tolerance, the tail peak, the total variation and
#: the peak of u, the energy.
TALLY = ("last_outside", "tail_peak", "variation", "peak_u", "energy")
LAST_OUTSIDE, TAIL_PEAK, VARIATION, PEAK_U, ENERGY_SUM = range(len(TALLY))
#: Stored samples: t, x, the inputs the plant received, the logs (and the law's command).
STORED_TYPE = types.Tuple((VECTOR, MATRIX, MATRIX, MATRIX))
#: Tallied metrics: (tally, u_previous, reference, tolerance, tail start, metrics).
TALLIED_TYPE = types.Tuple((MATRIX, MATRIX, VECTOR, F8, F8, MATRIX))


@kernel
def store_row(table, k, values, start=0):  # type: ignore[no-untyped-def]
    """table[k, start:start + values.size] = values, element by element (a slice assignment
    costs ~30 ns in numba)."""
    for i in range(values.size):
        table[k, start + i] = values[i]


@kernel
def store_sample(stored, clock, r, j, k, t, x, held, u, log, status):  # type: ignore[no-untyped-def]
    """The engine's log of sample k: t, x, the input the plant receives and the logs (with an
    actuator model, the law's command u in the columns after the logs)."""
    t_out, x_out, u_out, log_out = stored
    t_out[k] = t
    store_row(x_out, k, x)
    store_row(u_out, k, held)
    store_row(log_out, k, log)
    if log_out.shape[1] > log.size:
        store_row(log_out, k, u, log.size)


@kernel
def store_stop(stored, clock, r, j, status, end, x):  # type: ignore[no-untyped-def]
    """The engine's finish: the stop sample `end` of a run that stopped is filled like any
    other: its time and state x (the diverged or non-finite one, or the one whose control the
    law refused), the input held into it (the last one applied; 0 at the first sample) and NaN
    logs, since the law delivered nothing there."""
    if status == OK:
        return
    t_out, x_out, u_out, log_out = stored
    t_out[end] = clock[0] + end * clock[1]
    store_row(x_out, end, x)
    for i in range(u_out.shape[1]):
        u_out[end, i] = u_out[end - 1, i] if end > 0 else 0.0
    for i in range(log_out.shape[1]):
        log_out[end, i] = np.nan


@kernel
def tally_sample(tallied, clock, r, j, k, t, x, held, u, log, status):  # type: ignore[no-untyped-def]
    """The batch's log of sample k of trajectory j (block row r): its magnitude (max|x_i| or, with a
    reference, the angle errors', `fotsm.metrics.tracking.error_magnitude`) and, when the law
    delivered, the input the plant receives and its energy over the sample (none after the
    last)."""
    tally, u_previous, reference, tolerance, tail = tallied[0], tallied[1], tallied[2], tallied[3], tallied[4]
    Ts, n_samples = clock[1], clock[3]
    magnitude = error_magnitude(t, x, reference)
    tally[j, LAST_OUTSIDE] = note_outside(int(tally[j, LAST_OUTSIDE]), k, magnitude, tolerance)
    tally[j, TAIL_PEAK] = note_tail_peak(tally[j, TAIL_PEAK], t, tail, magnitude)
    if status != OK:
        return
    tally[j, VARIATION], tally[j, PEAK_U] = note_input(tally[j, VARIATION], tally[j, PEAK_U], k, held, u_previous[r])
    if k + 1 < n_samples:
        for i in range(held.size):
            tally[j, ENERGY_SUM] += held[i] * held[i] * Ts


@kernel
def tally_metrics(tallied, clock, r, j, status, end, x):  # type: ignore[no-untyped-def]
    """The batch's finish: trajectory j's metrics (columns `METRICS`) from its tally. The convergence time is the
    last sample time with a magnitude >= tol (t0 if none; inf, "not reached", unless it then
    stays within tol over the dwell); a run stopped early (status != OK) has t_conv = band =
    inf. Its chattering is over the samples up to its stop sample, whose input is the one
    held into it (`store_stop`): no variation."""
    tally, metrics = tallied[0][j], tallied[5][j]
    t0, Ts, n_samples = clock[0], clock[1], clock[3]
    t_end = t0 + end * Ts
    metrics[STATUS] = status
    if status != OK:
        metrics[T_CONV] = NOT_REACHED
        metrics[BAND] = np.inf
    else:
        settled = settled_sample(int(tally[LAST_OUTSIDE]), n_samples)
        metrics[T_CONV] = NOT_REACHED if settled == NOT_REACHED_SAMPLE else t0 + settled * Ts
        metrics[BAND] = tally[TAIL_PEAK]
    metrics[CHATTERING] = per_second(tally[VARIATION], t_end - t0)
    metrics[MAX_U] = tally[PEAK_U]
    metrics[T_END] = t_end
    metrics[ENERGY] = tally[ENERGY_SUM]

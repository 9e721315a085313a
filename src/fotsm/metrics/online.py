"""The metrics as per-sample updates, compiled: one implementation for stored runs and batches.

Every metric that both a stored run (`fotsm.simulate`) and the batch kernel
(`fotsm.simulation.batch`) report is made of the updates below. The batch kernel calls them
at each sample as it runs, storing nothing; the array functions of `fotsm.metrics` run the
same updates over a stored trajectory (`last_outside`, `tail_peak`, `input_totals`). So a
sweep row and `fotsm run` of the same trajectory give the same floats, bit for bit.

Reached, and for how long. With $m_k$ the measured magnitude at sample k ($\\max_i |x_i|$, a
tracking error, or $|s|$) and $k_o$ the last sample with $m_k \\ge$ tol, the signal is
*reached* at $t_{k_o}$ ($t_0$ if it was never outside) only if it then stays inside for at
least

$$D(N) = \\max\\bigl(10,\\ \\lceil 0.05\\,N \\rceil\\bigr)\\ \\text{samples of the run's}\\ N,$$

that is, for the rest of the run and at least the longer of 10 samples and 5% of the horizon;
otherwise the answer is "not reached" (`NOT_REACHED`, inf here, null in JSON). Why both
bounds: a discrete-time sliding mode rests in a band of width O(Ts), so a signal whose band
straddles the tolerance dips inside and out by chance; 10 samples is well beyond such a run of
chance samples. And a run stopped just after its last crossing has shown nothing about staying:
5% of the horizon (0.5 s of the paper's 10 s runs, whose states converge in 1.5 to 4.5 s) is
how long "stays" must have been seen for, and grows with the horizon, as the time a slow
drift needs to show does. Times measured
this way are unchanged by the dwell; only times too close to the end become "not reached"
(e.g. 9.9999 s on a 10 s run).
"""

from __future__ import annotations

import math

import numpy as np

from fotsm.kernels.jit import kernel

#: The shortest final stretch inside the tolerance, in samples, that counts as "reached".
MIN_DWELL_SAMPLES = 10
#: ... and as a share of the run's samples.
DWELL_SHARE = 0.05
#: The dwell, in words, for reports.
DWELL_TEXT = f"max({MIN_DWELL_SAMPLES} samples, {100 * DWELL_SHARE:g}% of the run)"
#: The value of a time that was not reached (null in JSON, "not reached" in tables).
NOT_REACHED = math.inf
#: `settled_sample` of a signal that did not stay inside long enough.
NOT_REACHED_SAMPLE = -1


@kernel
def note_outside(last_outside, k, magnitude, tol):  # type: ignore[no-untyped-def]
    """The last sample index with magnitude >= tol, after sample k (-1: none yet)."""
    return k if magnitude >= tol else last_outside


@kernel
def note_tail_peak(peak, t, tail_start, magnitude):  # type: ignore[no-untyped-def]
    """The peak of the magnitude over the samples at t >= tail_start, after this one."""
    return magnitude if t >= tail_start and magnitude > peak else peak


@kernel
def note_input(variation, peak, k, u, u_previous):  # type: ignore[no-untyped-def]
    """(sum of |u_i(k) - u_i(k-1)|, max |u_i|) after sample k; u_previous becomes u."""
    for i in range(u.size):
        peak = max(peak, abs(u[i]))
        if k > 0:
            variation += abs(u[i] - u_previous[i])
        u_previous[i] = u[i]
    return variation, peak


@kernel
def required_dwell(n_samples):  # type: ignore[no-untyped-def]
    """D(N): the samples a signal must stay inside at the end of a run of N (module doc)."""
    return max(MIN_DWELL_SAMPLES, math.ceil(DWELL_SHARE * n_samples))


@kernel
def settled_sample(last_outside, n_samples):  # type: ignore[no-untyped-def]
    """The sample the signal is inside from for good (its last one outside; 0 if never
    outside), or NOT_REACHED_SAMPLE if the final stretch inside is shorter than D(N)."""
    if n_samples - 1 - last_outside < required_dwell(n_samples):
        return NOT_REACHED_SAMPLE
    return max(last_outside, 0)


@kernel
def per_second(total, duration):  # type: ignore[no-untyped-def]
    """total / duration, 0 for a run of one sample."""
    return total / duration if duration > 0 else 0.0


@kernel
def last_outside(magnitudes, tol):  # type: ignore[no-untyped-def]
    """`note_outside` over a stored run: the last index with magnitude >= tol (-1: none)."""
    found = -1
    for k in range(magnitudes.size):
        found = note_outside(found, k, magnitudes[k], tol)
    return found


@kernel
def tail_peak(t, magnitudes, tail_start):  # type: ignore[no-untyped-def]
    """`note_tail_peak` over a stored run."""
    peak = 0.0
    for k in range(magnitudes.size):
        peak = note_tail_peak(peak, t[k], tail_start, magnitudes[k])
    return peak


@kernel
def input_totals(u, u_previous):  # type: ignore[no-untyped-def]
    """`note_input` over a stored run (u of shape (N, m); u_previous scratch of m)."""
    variation = 0.0
    peak = 0.0
    for k in range(u.shape[0]):
        variation, peak = note_input(variation, peak, k, u[k], u_previous)
    return variation, peak


def tail_start(t_first: float, t_last: float, tail: float) -> float:
    """The first time of the last `tail` share of [t_first, t_last] (the residual band's window)."""
    return t_first + (1.0 - min(float(tail), 1.0)) * (t_last - t_first)


def settled_time(t: np.ndarray, magnitudes: np.ndarray, tol: float) -> float:
    """The time from which `magnitudes` (at the times t) stay below tol, or `NOT_REACHED`."""
    values = np.ascontiguousarray(magnitudes, dtype=np.float64)
    sample = settled_sample(last_outside(values, float(tol)), values.size)
    return NOT_REACHED if sample == NOT_REACHED_SAMPLE else float(t[sample])

"""How fast and how close: convergence and reaching times, and the residual band.

Sampling sets a floor under every tolerance. A discrete-time sliding mode rests in a band whose
width grows with Ts: at Ts = 1e-3 the model-free loop of the paper's Case 2 rests in a band of
about 1e-3, so `convergence_time(..., tol=1e-3)` there measures the band, not the convergence.
Choose tolerances above the band that Ts allows (see `residual_band`); a tolerance below it
gives "not reached" or a time set by chance crossings.

A time is reported only when it was measured: the signal must stay within the tolerance for the
rest of the run, and for at least max(10 samples, 5% of the run) (`fotsm.metrics.online`);
otherwise the time is `NOT_REACHED` (inf; null in JSON, "not reached" in tables). The
functions run the compiled per-sample updates that the batch kernel runs online.
"""

from __future__ import annotations

import numpy as np

from fotsm._validation import positive, signal_rows, vector
from fotsm.kernels.jit import kernel
from fotsm.kernels.rk4 import max_abs
from fotsm.metrics.online import settled_time, tail_peak, tail_start


@kernel
def row_magnitudes(values, out):  # type: ignore[no-untyped-def]
    """out[k] = max_i |values[k, i]| (inf if a value is not finite), as the batch kernel measures."""
    for k in range(values.shape[0]):
        out[k] = max_abs(values[k])


def magnitudes(values: np.ndarray, name: str = "x", n_samples: int | None = None) -> np.ndarray:
    """$\\max_i |v_i|$ at each sample of a (N,) or (N, n) array (`name` in errors; of
    `n_samples` rows when given)."""
    matrix = signal_rows(name, values, n_samples)
    out = np.empty(matrix.shape[0])
    row_magnitudes(matrix, out)
    return out


def convergence_time(t: np.ndarray, x: np.ndarray, tol: float) -> float:
    """The last time $\\max_i |x_i| \\ge$ tol ($t_0$ if never), if the state then stays within
    tol over the dwell of `fotsm.metrics.online`; else `NOT_REACHED` (inf)."""
    times = vector("t", t)
    return settled_time(times, magnitudes(x, "x", times.size), positive("tol", tol))


def reaching_time(t: np.ndarray, s: np.ndarray, tol: float) -> float:
    """The last time $|s| \\ge$ tol ($\\max_i |s_i|$ for several), if s then stays within tol
    over the dwell of `fotsm.metrics.online`; else `NOT_REACHED` (inf)."""
    times = vector("t", t)
    return settled_time(times, magnitudes(s, "s", times.size), positive("tol", tol))


def residual_band(t: np.ndarray, x: np.ndarray, tail: float = 0.2) -> float:
    """$\\max_i |x_i|$ over the last `tail` fraction of the run: where the state rests."""
    share = positive("tail", tail)
    times = vector("t", t)
    return float(tail_peak(times, magnitudes(x, "x", times.size), tail_start(float(times[0]), float(times[-1]), share)))

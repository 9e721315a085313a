"""How much the control chatters, and what it costs.

Two indices, both comparable across sample periods and horizons:

- the total variation rate $\\frac{1}{T}\\sum_k |u_{k+1} - u_k|$ (units of u per second): a
  sgn-switching control of amplitude K at Ts scores about $2K/T_s$, a smooth one stays near
  the variation of its envelope;
- the high-frequency share: the fraction of the energy of $u - \\bar u$ above a cutoff
  frequency (50 Hz by default, well above the paper's 20 rad/s disturbance).
"""

from __future__ import annotations

import numpy as np

from fotsm._validation import positive, signal_rows, vector
from fotsm.metrics.online import input_totals, per_second


def _input_totals(u: np.ndarray, n_samples: int | None = None) -> tuple[float, float]:
    """(total variation, max |u_i|) by the batch kernel's per-sample update (`metrics.online`)."""
    matrix = signal_rows("u", u, n_samples)
    variation, peak = input_totals(matrix, np.zeros(matrix.shape[1]))
    return float(variation), float(peak)


def total_variation_rate(t: np.ndarray, u: np.ndarray) -> float:
    """$\\sum_k |u_{k+1} - u_k|$ divided by the duration; summed over inputs for several."""
    times = vector("t", t)
    return float(per_second(_input_totals(u, times.size)[0], float(times[-1] - times[0])))


def high_frequency_share(u: np.ndarray, Ts: float, cutoff_hz: float = 50.0) -> float:
    """The share of the spectral energy of $u - \\bar u$ above `cutoff_hz` (0 for constant u)."""
    period = positive("Ts", Ts)
    cutoff = positive("cutoff_hz", cutoff_hz)
    signal = signal_rows("u", u)
    spectrum = np.abs(np.fft.rfft(signal - signal.mean(axis=0), axis=0)) ** 2
    frequencies = np.fft.rfftfreq(signal.shape[0], d=period)
    total = float(np.sum(spectrum))
    if total == 0.0:
        return 0.0
    return float(np.sum(spectrum[frequencies > cutoff]) / total)


def max_jump(u: np.ndarray) -> float:
    """$\\max_k |u_{k+1} - u_k|$: the largest step between samples (a discontinuity shows here)."""
    values = signal_rows("u", u)
    return float(np.max(np.abs(np.diff(values, axis=0)))) if values.shape[0] > 1 else 0.0


def control_energy(t: np.ndarray, u: np.ndarray) -> float:
    """$\\int u^T u\\,dt$ with u held over each sample (exact for the zero-order hold)."""
    times = vector("t", t)
    values = signal_rows("u", u, times.size)
    steps = np.diff(times)
    return float(np.sum(np.sum(values[:-1] ** 2, axis=1) * steps))


def max_abs_control(u: np.ndarray) -> float:
    """$\\max_k |u_k|$ over all inputs."""
    return _input_totals(u)[1]

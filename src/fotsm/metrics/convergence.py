"""How fast and how close: convergence and reaching times, and the residual band.

Sampling sets a floor under every tolerance. A discrete-time sliding mode rests in a band whose
width grows with Ts: at Ts = 1e-3 the model-free loop of the paper's Case 2 rests in a band of
about 1e-3, so `convergence_time(..., tol=1e-3)` there measures the band, not the convergence.
Choose tolerances above the band that Ts allows (see `residual_band`); a tolerance below it
gives inf (never converged) or a time set by chance crossings.
"""

from __future__ import annotations

import numpy as np

from fotsm._validation import positive


def last_time_outside(t: np.ndarray, magnitude: np.ndarray, tol: float) -> float:
    """The last sample time at which `magnitude >= tol`; t[0] if never; inf if at the end.

    inf means "not within tol by the end of the run": the signal had not settled.
    """
    bound = positive("tol", tol)
    outside = np.flatnonzero(np.asarray(magnitude) >= bound)
    if outside.size == 0:
        return float(t[0])
    if outside[-1] == len(t) - 1:
        return float("inf")
    return float(t[outside[-1]])


def convergence_time(t: np.ndarray, x: np.ndarray, tol: float) -> float:
    """The last time $\\max_i |x_i| \\ge$ tol: from then on the state stays within tol."""
    states = np.asarray(x)
    magnitude = np.max(np.abs(states), axis=1) if states.ndim == 2 else np.abs(states)
    return last_time_outside(t, magnitude, tol)


def reaching_time(t: np.ndarray, s: np.ndarray, tol: float) -> float:
    """The last time $|s| \\ge$ tol: the time the sliding variable reaches its band for good."""
    values = np.asarray(s)
    magnitude = np.max(np.abs(values), axis=1) if values.ndim == 2 else np.abs(values)
    return last_time_outside(t, magnitude, tol)


def residual_band(t: np.ndarray, x: np.ndarray, tail: float = 0.2) -> float:
    """$\\max_i |x_i|$ over the last `tail` fraction of the run: where the state rests."""
    share = positive("tail", tail)
    states = np.asarray(x)
    magnitude = np.max(np.abs(states), axis=1) if states.ndim == 2 else np.abs(states)
    start = t[0] + (1.0 - min(share, 1.0)) * (t[-1] - t[0])
    return float(np.max(magnitude[np.asarray(t) >= start]))

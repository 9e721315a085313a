"""Estimates of $\\dot x_n$ from samples of $x_n$: the paper takes "the difference of $x_n$ in
consecutive sample times" (Section 3), which is `BackwardDifference`, the default.

Each estimator keeps three numbers of controller state: whether a sample has been seen, the
previous $x_n$, and the previous estimate. At the first sample there is no previous one, and
the estimate is `initial` (0 by default: the plant is taken to start at rest in $x_n$).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fotsm._validation import positive, real_number
from fotsm.kernels.jit import kernel

BACKWARD = 0
FILTERED = 1
#: The estimator's state slots: whether a sample has been seen, the previous x_n, the previous estimate.
MEMORY_NAMES = ("xn_seen", "xn_previous", "xn_dot_previous")
MEMORY_SIZE = len(MEMORY_NAMES)


@dataclass(frozen=True)
class BackwardDifference:
    """$\\hat{\\dot x}_n(t_k) = (x_n(t_k) - x_n(t_{k-1}))/T_s$."""

    initial: float = 0.0

    def __post_init__(self) -> None:
        real_number("initial", self.initial)

    def packed(self, Ts: float) -> tuple[float, float, float]:
        """(mode, coefficient, initial) for the kernel."""
        return float(BACKWARD), 0.0, float(self.initial)


@dataclass(frozen=True)
class FilteredDifference:
    """The backward difference through a first-order low-pass filter of time constant tau,
    discretised exactly: $v_k = a v_{k-1} + (1 - a)(x_n(t_k) - x_n(t_{k-1}))/T_s$, $a = e^{-T_s/\\tau}$.

    It trades a lag of about tau for less noise, for measured (noisy) states.
    """

    time_constant: float
    initial: float = 0.0

    def __post_init__(self) -> None:
        positive("time_constant", self.time_constant)
        real_number("initial", self.initial)

    def packed(self, Ts: float) -> tuple[float, float, float]:
        """(mode, coefficient a, initial) for the kernel."""
        return float(FILTERED), math.exp(-Ts / self.time_constant), float(self.initial)


DerivativeEstimator = BackwardDifference | FilteredDifference


@kernel
def estimate_derivative(xn, memory, Ts, mode, coefficient, initial):  # type: ignore[no-untyped-def]
    """The estimate of $\\dot x_n$ at this sample; `memory` is the estimator's 3 state slots."""
    if memory[0] == 0.0:
        memory[0] = 1.0
        memory[1] = xn
        memory[2] = initial
        return initial
    raw = (xn - memory[1]) / Ts
    memory[1] = xn
    estimate = raw
    if mode == FILTERED:
        estimate = coefficient * memory[2] + (1.0 - coefficient) * raw
    memory[2] = estimate
    return estimate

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
from fotsm.errors import ConfigurationError
from fotsm.kernels.jit import kernel
from fotsm.kernels.layout import Layout
from fotsm.manifold.kernels import manifold_terms

BACKWARD = 0
FILTERED = 1
#: The estimator's state slots: whether a sample has been seen, the previous x_n, the previous estimate.
MEMORY = Layout("xn_seen", "xn_previous", "xn_dot_previous")
M_SEEN, M_PREVIOUS, M_ESTIMATE = MEMORY.offsets("xn_seen", "xn_previous", "xn_dot_previous")
MEMORY_NAMES = MEMORY.fields
MEMORY_SIZE = MEMORY.size
#: The estimator's fields in a law's parameters, consecutive: (mode, coefficient, initial) of `packed`.
ESTIMATOR = Layout("deriv_mode", "deriv_coef", "deriv_initial")
E_MODE, E_COEFFICIENT, E_INITIAL = ESTIMATOR.offsets("deriv_mode", "deriv_coef", "deriv_initial")
ESTIMATOR_SIZE = ESTIMATOR.size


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


def estimator_fields(derivative: object, Ts: float) -> dict[str, float]:
    """The `ESTIMATOR` fields of `derivative` at sample period Ts, for a law's `Layout.pack`."""
    if not isinstance(derivative, BackwardDifference | FilteredDifference):
        raise ConfigurationError(f"derivative must be BackwardDifference or FilteredDifference; got {derivative!r}")
    return dict(zip(ESTIMATOR.fields, derivative.packed(Ts), strict=True))


@kernel
def estimate_derivative(xn, memory, Ts, mode, coefficient, initial):  # type: ignore[no-untyped-def]
    """The estimate of $\\dot x_n$ at this sample; `memory` is the estimator's 3 state slots."""
    if memory[M_SEEN] == 0.0:
        memory[M_SEEN] = 1.0
        memory[M_PREVIOUS] = xn
        memory[M_ESTIMATE] = initial
        return initial
    raw = (xn - memory[M_PREVIOUS]) / Ts
    memory[M_PREVIOUS] = xn
    estimate = raw
    if mode == FILTERED:
        estimate = coefficient * memory[M_ESTIMATE] + (1.0 - coefficient) * raw
    memory[M_ESTIMATE] = estimate
    return estimate


@kernel
def measured_sliding_variable(x, memory, Ts, estimator, beta, alphas):  # type: ignore[no-untyped-def]
    """$(\\hat{\\dot x}_n, \\sum_i \\beta_i \\operatorname{sig}^{\\alpha_i}(x_i), s)$ at this sample: s
    of Eq. (2) from the measured x and the estimate of $\\dot x_n$; `estimator` is the law's
    `ESTIMATOR` fields, `memory` the estimator's state slots."""
    xn_dot = estimate_derivative(x[x.size - 1], memory, Ts, estimator[E_MODE], estimator[E_COEFFICIENT], estimator[E_INITIAL])
    terms = manifold_terms(x, beta, alphas)
    return xn_dot, terms, xn_dot + terms  # Eq. (2)

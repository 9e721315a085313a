"""Estimates of $\\dot x_n$ from samples of $x_n$: the paper takes "the difference of $x_n$ in
consecutive sample times" (Section 3), which is `BackwardDifference`, the default;
`FilteredDifference` low-passes it, and `LevantDifferentiator` is Levant's robust exact
differentiator of any order.

Each estimator keeps three numbers of controller state: whether a sample has been seen, the
previous $x_n$, and the previous estimate. At the first sample there is no previous one, and
the estimate is `initial` (0 by default: the plant is taken to start at rest in $x_n$).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fotsm._validation import positive, positive_int, real_number
from fotsm.errors import ConfigurationError
from fotsm.kernels.jit import kernel
from fotsm.kernels.layout import Layout
from fotsm.manifold.kernels import manifold_terms, regularised_terms

BACKWARD = 0
FILTERED = 1
LEVANT = 2
#: Levant's gains lambda_0 .. lambda_5 of the recursive form, for orders up to 5 (Levant 2003).
LEVANT_GAINS = (1.1, 1.5, 3.0, 5.0, 8.0, 12.0)
#: The highest order of a differentiator (with gains given): its state has order + 1 entries.
MAX_LEVANT_ORDER = 20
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


@dataclass(frozen=True)
class LevantDifferentiator:
    """Levant's robust exact differentiator of order r (`order`) on $f = x_n$, in its
    recursive form, with $|f^{(r+1)}| \\le L$ (`lipschitz`):

    $$\\dot z_0 = v_0,\\quad v_0 = -\\lambda_r L^{1/(r+1)} |z_0 - f|^{r/(r+1)} \\operatorname{sgn}(z_0 - f) + z_1,$$
    $$\\dot z_i = v_i,\\quad v_i = -\\lambda_{r-i} L^{1/(r-i+1)} |z_i - v_{i-1}|^{(r-i)/(r-i+1)}
      \\operatorname{sgn}(z_i - v_{i-1}) + z_{i+1},\\quad i = 1..r-1,$$
    $$\\dot z_r = -\\lambda_0 L \\operatorname{sgn}(z_r - v_{r-1}),$$

    run in the discrete-time form Levant analyses for sampled measurements, the Euler step
    $z(t_{k+1}) = z(t_k) + T_s v(t_k)$ with $f(t_k)$ the sample (the accuracy is then
    $|z_i - f^{(i)}| \\le \\mu_i L T_s^{r + 1 - i}$ without noise, and of order
    $\\varepsilon^{(r+1-i)/(r+1)}$ with noise of magnitude $\\varepsilon$). The estimate of
    $\\dot x_n$ is $z_1$ after the step. `gains` are $\\lambda_0..\\lambda_r$; by default Levant's
    1.1, 1.5, 3, 5, 8, 12 (orders up to 5; give them for a higher order). At the first sample
    $z_0 = x_n$, $z_1$ = `initial` and the higher $z_i$ = 0.

    Reference: A. Levant, "Higher-order sliding modes, differentiation and output-feedback
    control", Int. J. Control 76 (2003) 924-941 (the differentiator, its gains, and its accuracy
    under sampling and under noise).
    """

    lipschitz: float
    order: int = 2
    gains: tuple[float, ...] | None = None
    initial: float = 0.0

    def __post_init__(self) -> None:
        positive("lipschitz", self.lipschitz)
        order = positive_int("order", self.order, maximum=MAX_LEVANT_ORDER)
        real_number("initial", self.initial)
        if self.gains is None:
            if order >= len(LEVANT_GAINS):
                raise ConfigurationError(
                    f"order = {order} has no default gains (Levant's go to order {len(LEVANT_GAINS) - 1}); "
                    f"give gains = [lambda_0, ..., lambda_{order}]"
                )
            return
        if isinstance(self.gains, str) or not isinstance(self.gains, Sequence | np.ndarray):
            raise ConfigurationError(f"gains must be a sequence of order + 1 = {order + 1} numbers > 0; got {self.gains!r}")
        gains = tuple(positive(f"gains[{i}]", g) for i, g in enumerate(self.gains))
        if len(gains) != order + 1:
            raise ConfigurationError(
                f"gains must have order + 1 = {order + 1} entries (lambda_0..lambda_{order}); got {len(gains)}"
            )
        object.__setattr__(self, "gains", gains)

    def packed(self, Ts: float) -> tuple[float, float, float]:
        """(mode, coefficient (unused), initial) for the kernel."""
        return float(LEVANT), 0.0, float(self.initial)

    def stages(self) -> np.ndarray:
        """The kernel's stage constants: $c_i = \\lambda_{r-i} L^{1/(r-i+1)}$ for i = 0..r-1,
        $c_r = \\lambda_0 L$, then the exponents $(r-i)/(r-i+1)$ for i = 0..r-1."""
        r = self.order
        gains = LEVANT_GAINS[: r + 1] if self.gains is None else self.gains
        coefficients = [gains[r - i] * self.lipschitz ** (1.0 / (r - i + 1)) for i in range(r)] + [gains[0] * self.lipschitz]
        return np.array(coefficients + [(r - i) / (r - i + 1) for i in range(r)])


DerivativeEstimator = BackwardDifference | FilteredDifference | LevantDifferentiator


def estimator_fields(derivative: object, Ts: float, *, levant: bool = False) -> dict[str, float]:
    """The `ESTIMATOR` fields of `derivative` at sample period Ts, for a law's `Layout.pack`;
    a `LevantDifferentiator` only for a law that runs it (`levant`: the paper's two laws)."""
    kinds = (BackwardDifference, FilteredDifference, LevantDifferentiator) if levant else (BackwardDifference, FilteredDifference)
    if not isinstance(derivative, kinds):
        names = " or ".join(kind.__name__ for kind in kinds)
        raise ConfigurationError(f"derivative must be {names}; got {derivative!r}")
    return dict(zip(ESTIMATOR.fields, derivative.packed(Ts), strict=True))


def estimator_arrays(derivative: DerivativeEstimator) -> tuple[np.ndarray, int]:
    """(the stage constants a Levant differentiator adds to the law's parameters, the state
    entries z_0..z_r it adds); nothing for the differences."""
    if isinstance(derivative, LevantDifferentiator):
        return derivative.stages(), derivative.order + 1
    return np.zeros(0), 0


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


@kernel
def levant_step(f, z, stages, Ts):  # type: ignore[no-untyped-def]
    """One Euler step of the recursive differentiator (see `LevantDifferentiator`) on the
    sample f; z = [z_0..z_r] in place."""
    r = z.size - 1
    v = f
    for i in range(r):
        e = z[i] - v
        v = -stages[i] * np.abs(e) ** stages[r + 1 + i] * np.sign(e) + z[i + 1]
        z[i] += Ts * v
    z[r] -= Ts * stages[r] * np.sign(z[r] - v)


@kernel
def differentiate(xn, memory, Ts, estimator, stages, z):  # type: ignore[no-untyped-def]
    """The estimate of $\\dot x_n$ by any of the three estimators: the differences through
    `estimate_derivative`, Levant's through `levant_step` on its state z."""
    if estimator[E_MODE] != LEVANT:
        return estimate_derivative(xn, memory, Ts, estimator[E_MODE], estimator[E_COEFFICIENT], estimator[E_INITIAL])
    if memory[M_SEEN] == 0.0:
        memory[M_SEEN] = 1.0
        z[0] = xn
        z[1] = estimator[E_INITIAL]
        for i in range(2, z.size):
            z[i] = 0.0
        return estimator[E_INITIAL]
    levant_step(xn, z, stages, Ts)
    return z[1]


@kernel
def regularised_sliding_variable(x, memory, Ts, estimator, beta, alphas, width, stages, z):  # type: ignore[no-untyped-def]
    """`measured_sliding_variable` with any of the three estimators (Levant's `stages` and
    state z) and the regularised power of width `width` (0: the exact one)."""
    xn_dot = differentiate(x[x.size - 1], memory, Ts, estimator, stages, z)
    terms = regularised_terms(x, beta, alphas, width)
    return xn_dot, terms, xn_dot + terms  # Eq. (2)

"""The chain of integrators of Eq. (1) with a sinusoidal disturbance whose amplitude and
frequency are plant parameters:

$$\\dot x_i = x_{i+1}\\ (i < n),\\qquad \\dot x_n = f(x,t) + A\\sin(\\omega t) + b(x,t)\\,u,$$

so $|d| \\le A$ and $|\\dot d| \\le A\\omega$. A and omega live in the parameter vector, not in the
compiled right-hand side: a whole grid of disturbances runs on one compiled plant
(`with_disturbance`). The paper's plants are the case A = 0.1, omega = 20 rad/s.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from fotsm._validation import non_negative, positive_int
from fotsm.errors import ConfigurationError
from fotsm.kernels.functions import ScalarFunction, ScalarLike, scalar_function
from fotsm.kernels.jit import RHS_SIGNATURE, try_compile
from fotsm.systems.base import Plant
from fotsm.systems.paper import cubic_velocity, fifth_of_cubic_velocity

P_AMPLITUDE, P_FREQUENCY = range(2)
PAPER_AMPLITUDE = 0.1
PAPER_FREQUENCY = 20.0


@functools.lru_cache(maxsize=256)
def sinusoidal_chain_rhs(f: ScalarFunction, b: ScalarFunction) -> Any:
    """`rhs(t, x, u, params, dx)` with d = params[0] sin(params[1] t), compiled when f, b are."""
    f_call, b_call = f.call, b.call

    def rhs(t: float, x: np.ndarray, u: np.ndarray, params: np.ndarray, dx: np.ndarray) -> None:
        n = x.size
        for i in range(n - 1):
            dx[i] = x[i + 1]
        disturbance = params[P_AMPLITUDE] * np.sin(params[P_FREQUENCY] * t)
        dx[n - 1] = f_call(t, x) + disturbance + b_call(t, x) * u[0]

    if f.compiled and b.compiled:
        return try_compile(rhs, RHS_SIGNATURE, "the sinusoidally disturbed chain")
    return rhs


class SinusoidallyDisturbedChain(Plant):
    """Eq. (1) of order n with f, b given as numbers or functions of (t, x), and
    d = amplitude sin(frequency t) (frequency in rad/s)."""

    def __init__(
        self,
        order: int,
        f: ScalarLike = 0.0,
        b: ScalarLike = 1.0,
        *,
        amplitude: float = PAPER_AMPLITUDE,
        frequency: float = PAPER_FREQUENCY,
        name: str = "chain with a sinusoidal disturbance",
    ) -> None:
        self.order = positive_int("order", order)
        self.f = scalar_function("f", f)
        self.b = scalar_function("b", b)
        self.amplitude = non_negative("amplitude", amplitude)
        self.frequency = non_negative("frequency", frequency)
        super().__init__(
            rhs=sinusoidal_chain_rhs(self.f, self.b),
            params=np.array([self.amplitude, self.frequency]),
            state_names=[f"x{i}" for i in range(1, self.order + 1)],
            input_names=["u"],
            name=name,
        )

    @property
    def disturbance_bound(self) -> float:
        """sup |d| = A."""
        return self.amplitude

    @property
    def disturbance_rate_bound(self) -> float:
        """sup |d'| = A omega."""
        return self.amplitude * self.frequency

    def disturbance(self, t: np.ndarray) -> np.ndarray:
        """d at the times t."""
        return self.amplitude * np.sin(self.frequency * np.asarray(t))

    def disturbance_rate(self, t: np.ndarray) -> np.ndarray:
        """d' at the times t."""
        return self.amplitude * self.frequency * np.cos(self.frequency * np.asarray(t))

    def with_disturbance(self, amplitude: float, frequency: float) -> SinusoidallyDisturbedChain:
        """The same plant (the same compiled rhs) with another disturbance."""
        return SinusoidallyDisturbedChain(
            self.order, self.f.source, self.b.source, amplitude=amplitude, frequency=frequency, name=self.name  # type: ignore[arg-type]
        )

    def check(self, t: float, x: np.ndarray) -> None:
        for part in (self.f, self.b):
            part.evaluate_checked(t, x)


def paper_plant(order: int) -> SinusoidallyDisturbedChain:
    """The paper's second- (Section 5.1) or third-order (Section 5.2) system, d = 0.1 sin(20 t)."""
    if order == 2:
        return SinusoidallyDisturbedChain(2, cubic_velocity, 1.0, name="second-order system (Section 5.1)")
    if order == 3:
        return SinusoidallyDisturbedChain(3, fifth_of_cubic_velocity, 1.0, name="third-order system (Section 5.2)")
    raise ConfigurationError(f"the paper has plants of order 2 and 3 only; got {order!r}")

"""The chain of integrators of Eq. (1) with a sinusoidal disturbance whose amplitude and
frequency are plant parameters:

$$\\dot x_i = x_{i+1}\\ (i < n),\\qquad \\dot x_n = f(x,t) + A\\sin(\\omega t) + b(x,t)\\,u,$$

so $|d| \\le A$ and $|\\dot d| \\le A\\omega$. A and omega live in the parameter vector, not in the
compiled right-hand side: a whole grid of disturbances runs on one compiled plant
(`with_disturbance`, or a sweep's `[sweep.system.parameters.amplitude]` and `.frequency`). The paper's plants are the case A = 0.1, omega = 20 rad/s.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from fotsm._validation import MAX_ORDER, non_negative, positive_int
from fotsm.kernels.functions import ScalarLike, scalar_function
from fotsm.kernels.jit import kernel
from fotsm.systems.base import Plant, require_parameters
from fotsm.systems.chain import chain_rhs, chain_state_names, shared_chain_integrator
from fotsm.systems.generated import compile_function_chain

P_AMPLITUDE, P_FREQUENCY = range(2)
PAPER_AMPLITUDE = 0.1
PAPER_FREQUENCY = 20.0


@kernel
def sinusoid(t, x, params):  # type: ignore[no-untyped-def]
    """d = params[0] sin(params[1] t): A sin(omega t)."""
    return params[P_AMPLITUDE] * np.sin(params[P_FREQUENCY] * t)


def disturbance_parameters(amplitude: float, frequency: float) -> tuple[float, float]:
    """A and omega of d = A sin(omega t), checked: both finite and >= 0."""
    return non_negative("amplitude", amplitude), non_negative("frequency", frequency)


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
        self.order = positive_int("order", order, maximum=MAX_ORDER)
        self.f = scalar_function("f", f)
        self.b = scalar_function("b", b)
        self.amplitude, self.frequency = disturbance_parameters(amplitude, frequency)
        generated = compile_function_chain(self.f, self.b, sinusoid)  # cached on disk: the paper's plants
        self._shared: Any = None if generated is None else generated[2]
        rhs = chain_rhs(self.f, self.b, sinusoid) if generated is None else generated[0]
        advance = None if generated is None else generated[1]
        super().__init__(
            rhs=rhs,
            advance=advance,
            params=np.array([self.amplitude, self.frequency]),
            state_names=chain_state_names(self.order),
            input_names=["u"],
            name=name,
        )

    @property
    def parameter_columns(self) -> Mapping[str, tuple[int, ...]]:
        """`amplitude` (A) and `frequency` (omega, rad/s) of d: what a sweep can vary per trajectory."""
        return {"amplitude": (P_AMPLITUDE,), "frequency": (P_FREQUENCY,)}

    @property
    def shared_advance(self) -> Any:
        """The block integrator whose rows share the disturbance (it depends on t alone): the
        generated one, or for f or b of the user's `fotsm.systems.chain.shared_chain_integrator`,
        compiled on first use."""
        return shared_chain_integrator(self.f, self.b, sinusoid) if self._shared is None else self._shared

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

    def with_parameters(self, values: Mapping[str, float]) -> SinusoidallyDisturbedChain:
        """The plant with some of `amplitude`, `frequency` changed."""
        given = self._given(values)
        return self.with_disturbance(given["amplitude"], given["frequency"])

    def check_parameters(self, values: Mapping[str, float]) -> None:
        """Refuse values `with_parameters` refuses (amplitude and frequency >= 0)."""
        given = self._given(values)
        disturbance_parameters(given["amplitude"], given["frequency"])

    def _given(self, values: Mapping[str, float]) -> dict[str, float]:
        require_parameters(self, values, f"the plant {self.name!r}")
        return {"amplitude": self.amplitude, "frequency": self.frequency, **values}

    def with_disturbance(self, amplitude: float, frequency: float) -> SinusoidallyDisturbedChain:
        """The same plant (the same compiled rhs) with another disturbance."""
        return SinusoidallyDisturbedChain(
            self.order,
            self.f.source,  # type: ignore[arg-type]
            self.b.source,  # type: ignore[arg-type]
            amplitude=amplitude,
            frequency=frequency,
            name=self.name,
        )

    def check(self, t: float, x: np.ndarray) -> None:
        for part in (self.f, self.b):
            part.evaluate_checked(t, x)

"""The paper's two plants (Section 5), both after Feng, Han and Yu (2014), with d = 0.1 sin(20 t)
(so $|\\dot d| \\le 2$): chains with a sinusoidal disturbance (`systems.sinusoidal`), whose
amplitude and frequency the comparisons vary.

Second order (Section 5.1): $\\dot x_1 = x_2$, $\\dot x_2 = x_2^3 + 0.1\\sin(20t) + u$.
Third order (Section 5.2): $\\dot x_3 = 0.2 x_2^3 + 0.1\\sin(20t) + u$.
"""

from __future__ import annotations

from fotsm.errors import ConfigurationError
from fotsm.kernels.jit import kernel
from fotsm.systems.sinusoidal import SinusoidallyDisturbedChain


@kernel
def cubic_velocity(t, x):  # type: ignore[no-untyped-def]
    """f of the second-order system: $x_2^3$."""
    return x[1] ** 3


@kernel
def fifth_of_cubic_velocity(t, x):  # type: ignore[no-untyped-def]
    """f of the third-order system: $0.2 x_2^3$."""
    return 0.2 * x[1] ** 3


def paper_second_order() -> SinusoidallyDisturbedChain:
    """The second-order system of Section 5.1 (Cases 1 and 2)."""
    return SinusoidallyDisturbedChain(2, cubic_velocity, 1.0, name="second-order system (Section 5.1)")


def paper_third_order() -> SinusoidallyDisturbedChain:
    """The third-order system of Section 5.2 (Cases 3 and 4)."""
    return SinusoidallyDisturbedChain(3, fifth_of_cubic_velocity, 1.0, name="third-order system (Section 5.2)")


def paper_plant(order: int) -> SinusoidallyDisturbedChain:
    """The paper's system of order 2 (Section 5.1) or 3 (Section 5.2)."""
    if order == 2:
        return paper_second_order()
    if order == 3:
        return paper_third_order()
    raise ConfigurationError(f"the paper has plants of order 2 and 3 only; got {order!r}")

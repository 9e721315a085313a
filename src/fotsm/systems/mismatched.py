"""Plants whose f and b differ from the paper's, for the claim that the model-free controller
needs no model (Section 4): the paper's plants with an unmodelled gravity-like term
$10\\sin x_1$, quadratic friction, and a state-dependent input gain $b(x) \\in [0.5, 0.8]$, while
the paper's model says $b = 1$. The disturbance stays the paper's $0.1\\sin(20t)$.

Second order: $\\dot x_2 = x_2^3 + 10\\sin x_1 - 2 x_2|x_2| + d + b(x) u$.
Third order:  $\\dot x_3 = 0.2 x_2^3 + 10\\sin x_1 - x_3|x_3| + d + b(x) u$.
Both with $b(x) = 0.5 + 0.3\\sin^2(x_1 + x_2)$: positive and bounded away from 0, with c = 1/b
and its derivative Lipschitz, as Assumption 2 asks.
"""

from __future__ import annotations

import numpy as np

from fotsm.kernels.jit import kernel
from fotsm.systems.sinusoidal import SinusoidallyDisturbedChain


@kernel
def pendulum_with_friction(t, x):  # type: ignore[no-untyped-def]
    """f of the second-order plant: $x_2^3 + 10\\sin x_1 - 2 x_2|x_2|$."""
    return x[1] ** 3 + 10.0 * np.sin(x[0]) - 2.0 * x[1] * abs(x[1])


@kernel
def third_order_with_friction(t, x):  # type: ignore[no-untyped-def]
    """f of the third-order plant: $0.2 x_2^3 + 10\\sin x_1 - x_3|x_3|$."""
    return 0.2 * x[1] ** 3 + 10.0 * np.sin(x[0]) - x[2] * abs(x[2])


@kernel
def weak_state_dependent_gain(t, x):  # type: ignore[no-untyped-def]
    """b of both plants: $0.5 + 0.3\\sin^2(x_1 + x_2) \\in [0.5, 0.8]$."""
    return 0.5 + 0.3 * np.sin(x[0] + x[1]) ** 2


def mismatched_second_order() -> SinusoidallyDisturbedChain:
    """The second-order plant with another f and a state-dependent b."""
    return SinusoidallyDisturbedChain(
        2, pendulum_with_friction, weak_state_dependent_gain, name="second-order system, f and b unlike the paper's"
    )


def mismatched_third_order() -> SinusoidallyDisturbedChain:
    """The third-order plant with another f and a state-dependent b."""
    return SinusoidallyDisturbedChain(
        3, third_order_with_friction, weak_state_dependent_gain, name="third-order system, f and b unlike the paper's"
    )

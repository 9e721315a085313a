"""The paper's two plants (Section 5), both after Feng, Han and Yu (2014).

Second order (Section 5.1): $\\dot x_1 = x_2$, $\\dot x_2 = x_2^3 + 0.1\\sin(20t) + u$.
Third order (Section 5.2): $\\dot x_3 = 0.2 x_2^3 + 0.1\\sin(20t) + u$.
"""

from __future__ import annotations

import numpy as np

from fotsm.kernels.jit import kernel
from fotsm.systems.chain import ChainSystem


@kernel
def cubic_velocity(t, x):  # type: ignore[no-untyped-def]
    """f of the second-order system: $x_2^3$."""
    return x[1] ** 3


@kernel
def fifth_of_cubic_velocity(t, x):  # type: ignore[no-untyped-def]
    """f of the third-order system: $0.2 x_2^3$."""
    return 0.2 * x[1] ** 3


@kernel
def paper_disturbance(t, x):  # type: ignore[no-untyped-def]
    """d of both systems: $0.1 \\sin(20 t)$, so $|\\dot d| \\le 2$."""
    return 0.1 * np.sin(20.0 * t)


def paper_second_order() -> ChainSystem:
    """The second-order system of Section 5.1 (Cases 1 and 2)."""
    return ChainSystem(2, f=cubic_velocity, d=paper_disturbance, b=1.0, name="second-order system (Section 5.1)")


def paper_third_order() -> ChainSystem:
    """The third-order system of Section 5.2 (Cases 3 and 4)."""
    return ChainSystem(
        3, f=fifth_of_cubic_velocity, d=paper_disturbance, b=1.0, name="third-order system (Section 5.2)"
    )

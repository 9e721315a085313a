"""The chain of integrators of Eq. (1), the plant class the paper treats:

$$\\dot x_i = x_{i+1}\\ (i < n),\\qquad \\dot x_n = f(x,t) + d(x,t) + b(x,t)\\,u.$$
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from fotsm._validation import positive_int
from fotsm.kernels.functions import ScalarFunction, ScalarLike, scalar_function
from fotsm.kernels.jit import RHS_SIGNATURE, try_compile
from fotsm.systems.base import Plant


@functools.lru_cache(maxsize=256)
def chain_rhs(f: ScalarFunction, d: ScalarFunction, b: ScalarFunction) -> Any:
    """`rhs(t, x, u, params, dx)` of Eq. (1), compiled when f, d and b are."""
    f_call, d_call, b_call = f.call, d.call, b.call

    def rhs(t: float, x: np.ndarray, u: np.ndarray, params: np.ndarray, dx: np.ndarray) -> None:
        n = x.size
        for i in range(n - 1):
            dx[i] = x[i + 1]
        dx[n - 1] = f_call(t, x) + d_call(t, x) + b_call(t, x) * u[0]  # Eq. (1)

    if f.compiled and d.compiled and b.compiled:
        return try_compile(rhs, RHS_SIGNATURE, "the chain system", glue=True)
    return rhs


class ChainSystem(Plant):
    """Eq. (1) of order n with f, d and b given as numbers or functions of (t, x).

    A function of (x, t), named so, is called in that order (see `fotsm.kernels.functions`).
    Assumption 1 asks d' continuous and bounded; the model-free law also asks b > 0 and
    bounded away from 0 (Assumption 2).
    """

    def __init__(
        self,
        order: int,
        f: ScalarLike = 0.0,
        d: ScalarLike = 0.0,
        b: ScalarLike = 1.0,
        *,
        name: str = "chain of integrators",
    ) -> None:
        n = positive_int("order", order)
        self.order = n
        self.f = scalar_function("f", f)
        self.d = scalar_function("d", d)
        self.b = scalar_function("b", b)
        super().__init__(
            rhs=chain_rhs(self.f, self.d, self.b),
            params=np.zeros(0),
            state_names=[f"x{i}" for i in range(1, n + 1)],
            input_names=["u"],
            name=name,
        )

    def check(self, t: float, x: np.ndarray) -> None:
        for part in (self.f, self.d, self.b):
            part.evaluate_checked(t, x)

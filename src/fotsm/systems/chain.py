"""The chain of integrators of Eq. (1), the plant class the paper treats:

$$\\dot x_i = x_{i+1}\\ (i < n),\\qquad \\dot x_n = f(x,t) + d(x,t) + b(x,t)\\,u.$$

One right-hand side (`chain_rhs`) serves every chain: the disturbance is a function
`d(t, x, params)` of the plant's parameter vector too, so that a chain whose disturbance is set
by parameters (`systems.sinusoidal`) runs a whole grid of them on one compiled plant.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import numpy as np

from fotsm._validation import MAX_ORDER, positive_int
from fotsm.kernels.functions import ScalarFunction, ScalarLike, scalar_function
from fotsm.kernels.jit import F8, RHS_SIGNATURE, SHARED_ADVANCE_SIGNATURE, VECTOR, is_compiled, try_compile
from fotsm.kernels.rk4 import advance_rows_sharing, tabulated_value
from fotsm.systems.base import Plant

#: `d(t, x, params) -> float`: the disturbance of Eq. (1), given the plant's parameters.
DISTURBANCE_SIGNATURE = F8(F8, VECTOR, VECTOR)

Disturbance = Callable[[float, np.ndarray, np.ndarray], float]


@runtime_checkable
class ModelledChain(Protocol):
    """A chain of Eq. (1) whose f and b are known (`ChainSystem`, the sinusoidally disturbed
    chain): what a controller given "the plant's own model" reads."""

    f: ScalarFunction
    b: ScalarFunction


@functools.lru_cache(maxsize=256)
def chain_rhs(f: ScalarFunction, b: ScalarFunction, disturbance: Disturbance) -> Any:
    """`rhs(t, x, u, params, dx)` of Eq. (1), compiled when f, b and the disturbance are."""
    f_call, b_call = f.call, b.call

    def rhs(t: float, x: np.ndarray, u: np.ndarray, params: np.ndarray, dx: np.ndarray) -> None:
        n = x.size
        for i in range(n - 1):
            dx[i] = x[i + 1]
        dx[n - 1] = f_call(t, x) + disturbance(t, x, params) + b_call(t, x) * u[0]  # Eq. (1)

    if f.compiled and b.compiled and is_compiled(disturbance):
        return try_compile(rhs, RHS_SIGNATURE, "the chain system", glue=True)
    return rhs


@functools.lru_cache(maxsize=256)
def shared_chain_integrator(f: ScalarFunction, b: ScalarFunction, disturbance: Disturbance) -> Any:
    """`shared_advance` (`fotsm.kernels.jit.SHARED_ADVANCE_SIGNATURE`) of a chain whose
    disturbance depends on t and the parameters only, not on x; None unless all are compiled.

    The rows of a block then share the disturbance: it is tabulated once per sample at the
    RK4 stage times (`fotsm.kernels.rk4.advance_rows_sharing`; once per row when the rows have
    parameters of their own) and each row runs `chain_rhs` with the tabulated values, which are
    the very floats the rhs computes itself: a row moves exactly as the plant's `advance` would.
    """
    if not (f.compiled and b.compiled and is_compiled(disturbance)):
        return None
    rhs = chain_rhs(f, b, tabulated_value)

    def shared_advance(t, X, U, P, first, Ts, substeps, stages, table, running):  # type: ignore[no-untyped-def]
        advance_rows_sharing(disturbance, rhs, t, X, U, P, first, Ts, substeps, stages, table, running)

    return try_compile(shared_advance, SHARED_ADVANCE_SIGNATURE, "the chain's block integrator", glue=True)


@functools.lru_cache(maxsize=256)
def function_disturbance(d: ScalarFunction) -> Disturbance:
    """The disturbance d(t, x) as a `d(t, x, params)` that ignores the parameters."""
    d_call = d.call

    def disturbance(t: float, x: np.ndarray, params: np.ndarray) -> float:
        return d_call(t, x)

    if d.compiled:
        return try_compile(disturbance, DISTURBANCE_SIGNATURE, "the disturbance", glue=True)
    return disturbance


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
        self.order = positive_int("order", order, maximum=MAX_ORDER)
        self.f = scalar_function("f", f)
        self.d = scalar_function("d", d)
        self.b = scalar_function("b", b)
        super().__init__(
            rhs=chain_rhs(self.f, self.b, function_disturbance(self.d)),
            params=np.zeros(0),
            state_names=chain_state_names(self.order),
            input_names=["u"],
            name=name,
        )

    def check(self, t: float, x: np.ndarray) -> None:
        for part in (self.f, self.d, self.b):
            part.evaluate_checked(t, x)


def chain_state_names(order: int) -> list[str]:
    """x1, ..., xn."""
    return [f"x{i}" for i in range(1, order + 1)]

"""What the baseline controllers that know the plant's model share.

Their law reads $z = [x_1, \\dots, x_n, f(t, x), b(t, x)]$, written by the model-based
controller's own `prepare` step (`model_based.model_prepare`), so every controller given a
model sees it the same way, right or wrong. Here: the checks of that input, the switching
functions, the relative-degree-one surface $s = x_n + \\sum_{i<n} c_i x_i$ of the conventional
laws, and their common base class.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from fotsm._validation import vector
from fotsm.controllers.base import LawParts, SampledController
from fotsm.controllers.paper.adaptive import all_finite
from fotsm.controllers.paper.model_based import model_prepare
from fotsm.errors import ConfigurationError
from fotsm.kernels.functions import ScalarFunction, ScalarLike, scalar_function
from fotsm.kernels.jit import kernel
from fotsm.kernels.status import Status
from fotsm.manifold.hurwitz import closed_loop_poles, is_hurwitz

#: What a law that knows the model needs besides x (the entries of `needs`).
MODEL = "model f, b"
DISTURBANCE_BOUND = "bound on |d|"
DISTURBANCE_RATE_BOUND = "bound on |d'|"


@kernel
def model_input_status(z, n):  # type: ignore[no-untyped-def]
    """OK, or why z = [x, f, b] cannot be used: a non-finite entry, or b(t, x) = 0."""
    if not all_finite(z):
        return Status.NONFINITE_INPUT
    if z[n + 1] == 0.0:
        return Status.SINGULAR_INPUT_GAIN
    return Status.OK


@kernel
def set_control(u, value):  # type: ignore[no-untyped-def]
    """u = value; the status of the control (OK or non-finite)."""
    u[0] = value
    if not np.isfinite(value):
        return Status.NONFINITE_CONTROL
    return Status.OK


@kernel
def switching(s, width):  # type: ignore[no-untyped-def]
    """sgn(s) for width 0, else the saturation sat(s / width) of a boundary layer |s| <= width."""
    if width == 0.0:
        return np.sign(s)
    return min(1.0, max(-1.0, s / width))


@kernel
def linear_surface(x, c):  # type: ignore[no-untyped-def]
    """$s = x_n + \\sum_{i<n} c_i x_i$ and the part of $\\dot s$ the state gives, $\\sum_{i<n} c_i x_{i+1}$."""
    n = x.size
    s = x[n - 1]
    drift = 0.0
    for i in range(n - 1):
        s += c[i] * x[i]
        drift += c[i] * x[i + 1]
    return s, drift


@kernel
def read_linear_surface(z, c):  # type: ignore[no-untyped-def]
    """(status, s, drift) of a law on the surface s = x_n + c^T x, from z = [x, f, b]."""
    n = z.size - 2
    status = model_input_status(z, n)
    if status != Status.OK:
        return status, 0.0, 0.0
    s, drift = linear_surface(z[:n], c)
    return status, s, drift


@kernel
def set_cancelling_control(u, z, drift, v):  # type: ignore[no-untyped-def]
    """$u = b^{-1}(-f - \\mathrm{drift} + v)$: the model and the state's part of $\\dot s$
    cancelled, so that $\\dot s = d + v$; the status of u."""
    n = z.size - 2
    return set_control(u, (-z[n] - drift + v) / z[n + 1])


def surface_gains(c: Sequence[float] | np.ndarray) -> np.ndarray:
    """`c = [c_1, ..., c_{n-1}]` of $s = x_n + \\sum_{i<n} c_i x_i$, checked: on s = 0 the state
    obeys $p^{n-1} + c_{n-1} p^{n-2} + \\dots + c_1$, which must be Hurwitz. Empty for n = 1."""
    if len(c) == 0:
        return np.zeros(0)
    gains = vector("c", c)
    if not is_hurwitz(gains):
        roots = np.array2string(closed_loop_poles(gains), precision=4, separator=", ")
        raise ConfigurationError(
            f"c = {gains.tolist()} is not Hurwitz: on s = 0 the state has the poles {roots}; every pole needs "
            "a negative real part (give the surface's poles instead)"
        )
    return gains


class KnownModelController(SampledController):
    """Base of the baselines given the model f, b (numbers or functions of (t, x), which may
    differ from the plant's): they read z = [x, f, b] and refuse b(t, x) = 0."""

    needs = (MODEL,)
    model_f: ScalarFunction
    model_b: ScalarFunction

    def __init__(
        self,
        *,
        law: Callable[..., int],
        params: np.ndarray,
        initial_state: np.ndarray,
        log_names: tuple[str, ...],
        f: ScalarLike,
        b: ScalarLike,
        Ts: float,
        n_states: int,
        config: dict[str, Any],
    ) -> None:
        self.model_f = scalar_function("f", f)
        self.model_b = scalar_function("b", b)
        parts = LawParts(
            law=law,
            params=np.ascontiguousarray(params, dtype=np.float64),
            initial_state=np.ascontiguousarray(initial_state, dtype=np.float64),
            work_size=0,
            log_names=log_names,
            n_inputs=1,
            prepare=model_prepare(self.model_f, self.model_b),
            prepare_params=np.zeros(0),
            z_size=n_states + 2,
        )
        super().__init__(Ts=Ts, n_states=n_states, parts=parts, config=config)

    def _describe_knowledge(self, z: np.ndarray) -> str:
        n = self.n_states
        return f", model f(t, x) = {z[n]:g}, b(t, x) = {z[n + 1]:g}"

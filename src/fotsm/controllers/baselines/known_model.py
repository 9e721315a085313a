"""What the baseline controllers that know the plant's model share.

Their law reads $z = [x_1, \\dots, x_n, f(t, x), b(t, x)]$, written by the model-based
controller's own `prepare` step (`model_based.GivenModel`), so every controller given a model
sees it the same way, right or wrong. Here: the checks of that input, the relative-degree-one
surface $s = x_n + \\sum_{i<n} c_i x_i$ of the conventional laws, and their base classes.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, ClassVar

import numpy as np

from fotsm._validation import vector
from fotsm.controllers.base import LawParts, SampledController
from fotsm.controllers.paper.adaptive import all_finite
from fotsm.controllers.paper.model_based import GivenModel
from fotsm.errors import ConfigurationError
from fotsm.kernels.functions import ScalarLike
from fotsm.kernels.jit import kernel
from fotsm.kernels.layout import Layout
from fotsm.kernels.status import NONFINITE_CONTROL, NONFINITE_INPUT, OK, SINGULAR_INPUT_GAIN
from fotsm.manifold.hurwitz import closed_loop_poles, is_hurwitz

#: What a law that knows the model needs besides x (the entries of `needs`).
MODEL = "model f, b"
DISTURBANCE_BOUND = "bound on |d|"
DISTURBANCE_RATE_BOUND = "bound on |d'|"
#: What follows the surface gains c in the parameters of a conventional law run with
#: discretization = "implicit": the sample period. An explicit law's vector ends with c, as it
#: always did (controller files written before still load).
IMPLICIT_TAIL = Layout("Ts")


@kernel
def model_input_status(z, n):  # type: ignore[no-untyped-def]
    """OK, or why z = [x, f, b] cannot be used: a non-finite entry, or b(t, x) = 0."""
    if not all_finite(z):
        return NONFINITE_INPUT
    if z[n + 1] == 0.0:
        return SINGULAR_INPUT_GAIN
    return OK


@kernel
def set_control(u, value):  # type: ignore[no-untyped-def]
    """u = value; the status of the control (OK or non-finite)."""
    u[0] = value
    if not np.isfinite(value):
        return NONFINITE_CONTROL
    return OK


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
    if status != OK:
        return status, 0.0, 0.0
    s, drift = linear_surface(z[:n], c)
    return status, s, drift


@kernel
def implicit_period(z, params, header):  # type: ignore[no-untyped-def]
    """T_s of a surface law run implicitly, or 0.0 when explicit: the entry after c, which starts
    at `header` and has n - 1 entries (n = z.size - 2), when there is one (`IMPLICIT_TAIL`)."""
    at = header + z.size - 3
    if params.size > at:
        return params[at]
    return 0.0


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


class KnownModelController(GivenModel, SampledController):
    """Base of the baselines given the model f, b (numbers or functions of (t, x), which may
    differ from the plant's): they read z = [x, f, b] and refuse b(t, x) = 0."""

    needs: ClassVar[tuple[str, ...]] = (MODEL,)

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
        layout: Layout | None = None,
    ) -> None:
        prepare = self._take_model(f, b)
        packed = np.ascontiguousarray(params, dtype=np.float64)
        parts = LawParts(
            law=law,
            params=packed,
            initial_state=np.ascontiguousarray(initial_state, dtype=np.float64),
            work_size=0,
            log_names=log_names,
            n_inputs=1,
            prepare=prepare,
            prepare_params=np.zeros(0),
            z_size=n_states + 2,
            param_names=() if layout is None else layout.names(packed),
        )
        super().__init__(Ts=Ts, n_states=n_states, parts=parts, config=config)


class LinearSurfaceController(KnownModelController):
    """Base of the baselines on the surface $s = x_n + \\sum_{i<n} c_i x_i$ (`read_linear_surface`):
    their parameters are a `Layout` whose last block, "c", holds the checked surface gains, then,
    for `implicit`, `IMPLICIT_TAIL` (`implicit_period` reads it)."""

    c: np.ndarray

    def __init__(
        self,
        c: Sequence[float] | np.ndarray,
        *,
        layout: Layout,
        header: dict[str, float],
        law: Callable[..., int],
        initial_state: np.ndarray,
        log_names: tuple[str, ...],
        f: ScalarLike,
        b: ScalarLike,
        Ts: float,
        config: dict[str, Any],
        implicit: bool = False,
    ) -> None:
        self.c = surface_gains(c)
        tail = IMPLICIT_TAIL.pack(Ts=Ts) if implicit else np.zeros(0)
        super().__init__(
            law=law,
            params=np.concatenate([layout.pack(**header, c=self.c), tail]),
            initial_state=initial_state,
            log_names=log_names,
            f=f,
            b=b,
            Ts=Ts,
            n_states=self.c.size + 1,
            config=config,
            layout=layout,
        )

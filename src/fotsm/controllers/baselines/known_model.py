"""What the baseline controllers that know the plant's model share.

Their law reads $z = [x_1, \\dots, x_n, f(t, x), b(t, x)]$, written by the model-based
controller's own `prepare` step (`model_based.GivenModel`), so every controller given a model
sees it the same way, right or wrong. Here: the checks of that input, the kernels of the
relative-degree-one surface $s = x_n + \\sum_{i<n} c_i x_i$ of the conventional laws (its gains
are declared by `controllers.fields.surface`), and their base classes.
"""

from __future__ import annotations

from typing import Any, ClassVar, TypeVar

import numpy as np

from fotsm.controllers.base import LawParts
from fotsm.controllers.design import DeclaredController, Design
from fotsm.controllers.fields import surface_vector
from fotsm.controllers.paper.adaptive import all_finite
from fotsm.controllers.paper.model_based import GivenModel
from fotsm.kernels.functions import ScalarLike
from fotsm.kernels.jit import kernel
from fotsm.kernels.layout import Layout
from fotsm.kernels.status import NONFINITE_CONTROL, NONFINITE_INPUT, OK, SINGULAR_INPUT_GAIN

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


class KnownModelDesign(Design):
    """What the designs of the baselines given the model share (annotations, not fields: each
    design declares its own): the model f, b and the sample period."""

    f: ScalarLike
    b: ScalarLike
    Ts: float


K = TypeVar("K", bound=KnownModelDesign)


class KnownModelController(GivenModel, DeclaredController[K]):
    """Base of the baselines given the model f, b (numbers or functions of (t, x), which may
    differ from the plant's): they read z = [x, f, b] and refuse b(t, x) = 0."""

    needs: ClassVar[tuple[str, ...]] = (MODEL,)
    #: A law on a linear surface: its gains c (`_surface_parts`).
    c: np.ndarray

    def _model_parts(
        self,
        design: K,
        *,
        law: Any,
        layout: Layout,
        params: np.ndarray,
        initial_state: np.ndarray,
        log_names: tuple[str, ...],
        n_states: int,
        state_names: tuple[str, ...] = (),
        param_names: tuple[str, ...] = (),
    ) -> tuple[LawParts, int]:
        """The parts of a law on z = [x, f, b] (no work array, one input), and n_states;
        `params` packed by `layout` (which names them); `state_names` are its state `Layout`'s
        fields (state0, ... when not given: the laws whose files were first written so);
        `param_names` name `params` when `layout` alone does not."""
        packed = np.ascontiguousarray(params, dtype=np.float64)
        parts = LawParts(
            law=law,
            params=packed,
            initial_state=np.ascontiguousarray(initial_state, dtype=np.float64),
            work_size=0,
            log_names=log_names,
            n_inputs=1,
            prepare=self._take_model(design.f, design.b),
            prepare_params=np.zeros(0),
            z_size=n_states + 2,
            param_names=param_names or layout.names(packed),
            state_names=state_names,
        )
        return parts, n_states

    def _surface_parts(
        self,
        design: K,
        *,
        law: Any,
        layout: Layout,
        header: dict[str, float],
        relative_degree: int = 1,
        implicit: bool = False,
        **parts: Any,
    ) -> tuple[LawParts, int]:
        """The parts of a law on the linear surface of the design's gains `c` (of relative
        degree `relative_degree` in u; Hurwitz, as its declaration checks): `layout` packs the
        `header` values, then c, then for `implicit` `IMPLICIT_TAIL` (`implicit_period` reads it);
        `parts` are `_model_parts`'s initial state, log and state names."""
        self.c = surface_vector(design.c)  # type: ignore[attr-defined]
        params = layout.pack(**header, c=self.c)
        names = layout.names(params)
        if implicit:
            tail = IMPLICIT_TAIL.pack(Ts=design.Ts)
            params, names = np.concatenate([params, tail]), names + IMPLICIT_TAIL.names(tail)
        return self._model_parts(
            design, law=law, layout=layout, params=params, n_states=self.c.size + relative_degree, param_names=names, **parts
        )

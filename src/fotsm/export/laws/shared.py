"""C mirrors of what several laws share: the estimate of x_n' (`fotsm.controllers.derivative`),
the state part of the manifold, Eq. (2) (`fotsm.manifold.kernels.manifold_terms`), and the
check of a known model's input (`fotsm.controllers.known_model`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from fotsm.controllers.base import SampledController
from fotsm.controllers.derivative import (
    FILTERED,
    BackwardDifference,
    FilteredDifference,
)
from fotsm.errors import ConfigurationError
from fotsm.export.precision import Precision

DERIVATIVE_TYPES = """
/* The estimator of x_n' (fotsm.controllers.derivative): a backward difference, optionally
 * low-pass filtered, v_k = a v_{k-1} + (1 - a) (x_n(t_k) - x_n(t_{k-1})) / Ts. */
typedef struct {
    $real Ts;          /* the sample period (s) */
    int filtered;      /* 1: filtered difference, 0: backward difference */
    $real coefficient; /* a = exp(-Ts / tau) of the filtered difference */
    $real initial;     /* the estimate at the first sample */
} ${p}_derivative_design;
"""

DERIVATIVE_FUNCTIONS = """
/* The estimate of x_n' at this sample; memory = [seen, previous x_n, previous estimate]. */
static $real ${p}_estimate_derivative(const ${p}_derivative_design *d, $real xn, $real *memory)
{
    $real raw;
    $real estimate;
    if (memory[0] == $zero) {
        memory[0] = $one;
        memory[1] = xn;
        memory[2] = d->initial;
        return d->initial;
    }
    raw = (xn - memory[1]) / d->Ts;
    memory[1] = xn;
    estimate = raw;
    if (d->filtered) {
        estimate = d->coefficient * memory[2] + ($one - d->coefficient) * raw;
    }
    memory[2] = estimate;
    return estimate;
}

/* sum_i beta_i sig^alpha_i(x_i): the state part of the manifold s, Eq. (2). */
static $real ${p}_manifold_terms(const $real *x, const $real *beta, const $real *alphas, size_t n)
{
    $real total = $zero;
    size_t i;
    for (i = 0; i < n; ++i) {
        total += beta[i] * ${p}_sig(x[i], alphas[i]);
    }
    return total;
}
"""

KNOWN_MODEL_FUNCTIONS = """
/* OK, or why z = [x, f, b] cannot be used: a non-finite entry, or b(t, x) = 0. */
static int ${p}_model_input_status(const $real *z, size_t n)
{
    if (!${p}_all_finite(z, n + 2)) {
        return ${P}_NONFINITE_INPUT;
    }
    if (z[n + 1] == $zero) {
        return ${P}_SINGULAR_INPUT_GAIN;
    }
    return ${P}_OK;
}

/* u = value; the status of the control (OK or non-finite). */
static int ${p}_set_control($real *u, $real value)
{
    u[0] = value;
    if (!isfinite(value)) {
        return ${P}_NONFINITE_CONTROL;
    }
    return ${P}_OK;
}
"""


def config_of(controller: SampledController) -> Mapping[str, Any]:
    """The controller's design parameters (the keyword arguments that rebuild it)."""
    return controller.config


def derivative_initialiser(estimator: object, Ts: float, precision: Precision) -> str:
    """The initialiser of a `${p}_derivative_design` for `estimator` at sample period Ts."""
    if not isinstance(estimator, BackwardDifference | FilteredDifference):
        raise ConfigurationError(f"C export knows the estimators BackwardDifference and FilteredDifference; got {estimator!r}")
    mode, coefficient, initial = estimator.packed(Ts)
    filtered = "1" if mode == FILTERED else "0"
    return "{" + f"{precision.literal(Ts)}, {filtered}, {precision.literal(coefficient)}, {precision.literal(initial)}" + "}"


def require_state_names(controller: SampledController, expected: tuple[str, ...]) -> None:
    """Refuse a controller whose state is not laid out as the emitter writes it (by its names,
    or by its size where the controller leaves its entries unnamed)."""
    unnamed = tuple(f"state{i}" for i in range(len(expected)))
    if tuple(controller.state_names) not in (expected, unnamed):
        raise ConfigurationError(
            f"C export of {type(controller).__name__} expects the state {', '.join(expected)}; "
            f"this controller has {', '.join(controller.state_names)}"
        )


def state_values(controller: SampledController) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(the state now, the design's initial state), flat in `state_names` order."""
    return tuple(controller.state.tolist()), tuple(controller.law_parts().initial_state.tolist())


def const_array(name: str, values: object, precision: Precision, comment: str) -> str:
    """A `static const` array of the file (at least one entry, as C requires)."""
    numbers = [float(v) for v in np.ravel(np.asarray(values, dtype=np.float64))] or [0.0]
    return f"\n/* {comment} */\nstatic const {precision.ctype} {name}[{len(numbers)}] = {{{precision.literals(numbers)}}};\n"

"""C mirrors of what several laws share: the estimate of x_n' (`fotsm.controllers.derivative`:
the differences, and Levant's differentiator), the state part of the manifold, Eq. (2), exact or
regularised (`fotsm.manifold.kernels`), the anti-windup of an integrator
(`fotsm.controllers.anti_windup`), and the check of a known model's input
(`fotsm.controllers.known_model`). The options' templates (`LEVANT_FUNCTIONS`,
`REGULARISED_FUNCTIONS`, `ANTI_WINDUP_TYPES` and `ANTI_WINDUP_FUNCTIONS`) are emitted only for
a controller that uses them.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from fotsm.controllers.anti_windup import BACK_CALCULATION, CLAMPING, AntiWindup
from fotsm.controllers.base import SampledController
from fotsm.controllers.derivative import (
    FILTERED,
    BackwardDifference,
    FilteredDifference,
    LevantDifferentiator,
)
from fotsm.errors import ConfigurationError
from fotsm.transpile.precision import Precision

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
"""

MANIFOLD_FUNCTIONS = """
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

LEVANT_FUNCTIONS = """
/* One Euler step of Levant's recursive differentiator on the sample f, z = [z_0..z_r] in place
 * (levant_step): v_0 = f; v_i = -c_i |z_i - v_{i-1}|^{p_i} sgn(z_i - v_{i-1}) + z_{i+1},
 * z_i += Ts v_i; z_r -= Ts c_r sgn(z_r - v_{r-1}); stages = [c_0..c_r, p_0..p_{r-1}]. */
static void ${p}_levant_step($real f, $real *z, const $real *stages, $real Ts)
{
    size_t r = ${P}_LEVANT_ORDER;
    size_t i;
    $real v = f;
    for (i = 0; i < r; ++i) {
        $real e = z[i] - v;
        v = -stages[i] * $pow($fabs(e), stages[r + 1 + i]) * ${p}_sign(e) + z[i + 1];
        z[i] += Ts * v;
    }
    z[r] -= Ts * stages[r] * ${p}_sign(z[r] - v);
}

/* The estimate of x_n' by Levant's differentiator (differentiate; of the design d only Ts and
 * the initial estimate): z_1 after the step; at the first sample z_0 = x_n, z_1 = the initial
 * estimate, the higher z_i = 0. */
static $real ${p}_levant_derivative(const ${p}_derivative_design *d, const $real *stages, $real xn, $real *memory, $real *z)
{
    size_t i;
    if (memory[0] == $zero) {
        memory[0] = $one;
        z[0] = xn;
        z[1] = d->initial;
        for (i = 2; i <= ${P}_LEVANT_ORDER; ++i) {
            z[i] = $zero;
        }
        return d->initial;
    }
    ${p}_levant_step(xn, z, stages, d->Ts);
    return z[1];
}
"""

REGULARISED_FUNCTIONS = """
/* The regularised power sig^a_w(v) (regularised_power): the cubic
 * w^(a-1) ((3 - a)/2 v - (1 - a)/2 v^3 / w^2) for |v| < w, else sig^a(v). */
static $real ${p}_regularised_power($real v, $real a, $real width)
{
    if (width == $zero || a == $one || $fabs(v) >= width) {
        return ${p}_sig(v, a);
    }
    return $pow(width, a - $one) * ($half * ($three - a) * v - $half * ($one - a) * v * v * v / (width * width));
}

/* sum_i beta_i sig^alpha_i_w(x_i) (regularised_terms): Eq. (2)'s state part with the
 * regularised power; the exact one for width 0. */
static $real ${p}_regularised_terms(const $real *x, const $real *beta, const $real *alphas, $real width, size_t n)
{
    $real total = $zero;
    size_t i;
    if (width == $zero) {
        return ${p}_manifold_terms(x, beta, alphas, n);
    }
    for (i = 0; i < n; ++i) {
        total += beta[i] * ${p}_regularised_power(x[i], alphas[i], width);
    }
    return total;
}
"""

ANTI_WINDUP_TYPES = """
/* The anti-windup of the integrator (fotsm.controllers.anti_windup): the scheme, Ts / T_t
 * and the actuator's limits [low, high]. */
typedef struct {
    int mode;   /* $clamping: clamping, $back_calculation: back-calculation */
    $real rate; /* Ts / T_t of back-calculation */
    $real low;  /* u_min */
    $real high; /* u_max */
} ${p}_anti_windup;
"""

ANTI_WINDUP_FUNCTIONS = """
/* limit_integrator: the limited output v_k, and I_k in *integral, from I_{k-1} = previous,
 * the law's update *integral and the output o(I) = offset + slope I. */
static $real ${p}_limit_integrator(const ${p}_anti_windup *w, $real previous, $real *integral, $real offset, $real slope)
{
    $real candidate = *integral;
    $real raw = offset + slope * candidate;
    $real limited = ${p}_min(${p}_max(raw, w->low), w->high);
    if (w->mode == $clamping) {
        $real step = slope * (candidate - previous);
        if ((raw > w->high && step > $zero) || (raw < w->low && step < $zero)) {
            *integral = previous;
            return ${p}_min(${p}_max(offset + slope * previous, w->low), w->high);
        }
        return limited;
    }
    *integral = candidate + w->rate * (limited - raw) / slope;
    return limited;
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
    """The initialiser of a `${p}_derivative_design` for `estimator` at sample period Ts (a
    `LevantDifferentiator` keeps its stages apart: `levant_stages`)."""
    if not isinstance(estimator, BackwardDifference | FilteredDifference | LevantDifferentiator):
        raise ConfigurationError(
            f"C export knows the estimators BackwardDifference, FilteredDifference and LevantDifferentiator; got {estimator!r}"
        )
    mode, coefficient, initial = estimator.packed(Ts)
    filtered = "1" if mode == FILTERED else "0"
    return "{" + f"{precision.literal(Ts)}, {filtered}, {precision.literal(coefficient)}, {precision.literal(initial)}" + "}"


def anti_windup_initialiser(anti_windup: AntiWindup, Ts: float, precision: Precision) -> str:
    """The initialiser of a `${p}_anti_windup` for `anti_windup` at sample period Ts."""
    mode, rate, low, high = anti_windup.packed(Ts)
    return "{" + f"{int(mode)}, {precision.literals([rate, low, high])}" + "}"


def option_values(precision: Precision) -> dict[str, str]:
    """What the options' templates need besides the type and the prefix."""
    return {
        "three": precision.literal(3.0),
        "clamping": str(CLAMPING),
        "back_calculation": str(BACK_CALCULATION),
    }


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

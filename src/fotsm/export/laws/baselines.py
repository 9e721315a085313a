"""C of the chain baselines that know the model f, b: Feng, Han and Yu's FOTSM
(`fotsm.controllers.feng`), the linear sliding mode with sgn or a boundary layer
(`linear_smc`), the nonsingular terminal sliding mode (`ntsm`) and the super-twisting
algorithm (`super_twisting`). Each reads z = [x, f(t, x), b(t, x)] as its kernel does.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from fotsm.controllers.baselines.feng import FengFOTSMController
from fotsm.controllers.baselines.known_model import KnownModelController
from fotsm.controllers.baselines.linear_smc import LinearSlidingModeController
from fotsm.controllers.baselines.ntsm import NonsingularTSMController
from fotsm.controllers.baselines.super_twisting import SuperTwistingController
from fotsm.controllers.derivative import MEMORY_NAMES
from fotsm.export.laws.shared import (
    DERIVATIVE_FUNCTIONS,
    DERIVATIVE_TYPES,
    KNOWN_MODEL_FUNCTIONS,
    MANIFOLD_FUNCTIONS,
    config_of,
    const_array,
    derivative_initialiser,
    require_state_names,
    state_values,
)
from fotsm.export.models import MODEL_INPUT, model_code
from fotsm.transpile.precision import Precision
from fotsm.export.program import LawCode

KNOWN_MODEL_STEP = (
    MODEL_INPUT
    + """    status = ${p}_law(z, &next, out);
"""
)

LINEAR_SURFACE = """
/* s = x_n + sum_{i<n} c_i x_i, and the state's part of s', sum_{i<n} c_i x_{i+1}. */
static $real ${p}_linear_surface(const $real *x, $real *drift)
{
    size_t n = ${P}_N_STATES;
    size_t i;
    $real s = x[n - 1];
    *drift = $zero;
    for (i = 0; i + 1 < n; ++i) {
        s += ${p}_c[i] * x[i];
        *drift += ${p}_c[i] * x[i + 1];
    }
    return s;
}

/* A law on that surface that cancels the model: u = b^-1 (-f - sum c_i x_{i+1} + v), v of the law. */
static int ${p}_law(const $real *z, ${p}_state *state, $real *u)
{
    size_t n = ${P}_N_STATES;
    $real drift;
    $real s;
    int status = ${p}_model_input_status(z, n);
    if (status != ${P}_OK) {
        return status;
    }
    s = ${p}_linear_surface(z, &drift);
    return ${p}_set_control(u, (-z[n] - drift + ${p}_surface_control(s, state)) / z[n + 1]);
}
"""

FENG = """
static const ${p}_derivative_design ${p}_derivative = $derivative_design;
static const $real ${p}_gain = $gain;               /* k_d + k_T + eta */
static const $real ${p}_filter = $filter;           /* exp(-T Ts) */
static const $real ${p}_filter_gain = $filter_gain; /* (1 - exp(-T Ts)) / T, or Ts for T = 0 */

/* One sample of Feng, Han and Yu's law: u = b^-1 (u_eq + u_n), u_n' + T u_n = v. */
static int ${p}_law(const $real *z, ${p}_state *state, $real *u)
{
    size_t n = ${P}_N_STATES;
    $real xn_dot;
    $real terms;
    $real s;
    $real v;
    int status = ${p}_model_input_status(z, n);
    if (status != ${P}_OK) {
        return status;
    }
    xn_dot = ${p}_estimate_derivative(&${p}_derivative, z[n - 1], state->memory);
    terms = ${p}_manifold_terms(z, ${p}_beta, ${p}_alphas, n);
    s = xn_dot + terms; /* Eq. (2) */
    v = -${p}_gain * ${p}_sign(s);
    state->u_n = ${p}_filter * state->u_n + ${p}_filter_gain * v; /* u_n' + T u_n = v */
    state->log[0] = s;
    state->log[1] = state->u_n;
    return ${p}_set_control(u, (-z[n] - terms + state->u_n) / z[n + 1]); /* u = b^-1 (u_eq + u_n) */
}
"""

LINEAR_SMC = """
static const $real ${p}_K = $K;         /* the switching gain */
static const $real ${p}_q = $q;         /* the reaching gain */
static const $real ${p}_layer = $layer; /* the boundary layer width (0: sgn) */

/* sgn(s) for width 0, else sat(s / width) of the boundary layer. */
static $real ${p}_switching($real s, $real width)
{
    if (width == $zero) {
        return ${p}_sign(s);
    }
    return ${p}_min($one, ${p}_max(-$one, s / width));
}

/* v of the linear sliding mode law: -q s - K sw(s), so that u = b^-1 (-f - sum c_i x_{i+1} - q s - K sw(s)). */
static $real ${p}_surface_control($real s, ${p}_state *state)
{
    state->log[0] = s;
    return -${p}_q * s - ${p}_K * ${p}_switching(s, ${p}_layer);
}
"""

NTSM = """
static const $real ${p}_beta = $beta;   /* beta > 0 */
static const $real ${p}_ratio = $ratio; /* p / q in (1, 2) */
static const $real ${p}_K = $K;         /* the switching gain */

/* One sample of the NTSM law: s = x1 + sig^{p/q}(x2) / beta,
 * u = -b^-1 (f + beta q/p sig^{2 - p/q}(x2) + K sgn(s)). */
static int ${p}_law(const $real *z, ${p}_state *state, $real *u)
{
    $real s;
    int status = ${p}_model_input_status(z, 2);
    if (status != ${P}_OK) {
        return status;
    }
    s = z[0] + ${p}_sig(z[1], ${p}_ratio) / ${p}_beta;
    state->log[0] = s;
    return ${p}_set_control(u, -(z[2] + ${p}_beta / ${p}_ratio * ${p}_sig(z[1], $two - ${p}_ratio) + ${p}_K * ${p}_sign(s)) / z[3]);
}
"""

SUPER_TWISTING = """
static const $real ${p}_Ts = $Ts; /* the sample period (s) */
static const $real ${p}_k1 = $k1;
static const $real ${p}_k2 = $k2;

/* v of the super-twisting law: -k1 sig^{1/2}(s) + w, with w' = -k2 sgn(s) stepped by Euler. */
static $real ${p}_surface_control($real s, ${p}_state *state)
{
    state->w -= ${p}_Ts * ${p}_k2 * ${p}_sign(s);
    state->log[0] = s;
    state->log[1] = state->w;
    /* sig^{1/2}(s): numba's code computes the constant power 0.5 as a square root */
    return -${p}_k1 * (${p}_sign(s) * ${p}_sqrt_power($fabs(s))) + state->w;
}
"""


@dataclass(frozen=True)
class Baseline:
    """What differs between the baselines: the C of the law, its state and its constants."""

    title: str
    equations: str
    template: str
    members: str
    state_names: tuple[str, ...]
    nest: Callable[[list[float]], list[object]]
    helpers: frozenset[str]
    needs_surface: bool = False
    needs_derivative: bool = False


def _feng(controller: FengFOTSMController, precision: Precision, prefix: str) -> tuple[Baseline, dict[str, str], str]:
    config = config_of(controller)
    pole, period = float(config["T"]), float(config["Ts"])
    decay = math.exp(-pole * period)
    gain = -math.expm1(-pole * period) / pole if pole > 0 else period
    values = {
        "derivative_design": derivative_initialiser(config["derivative"], period, precision),
        "gain": precision.literal(controller.switching_gain),
        "filter": precision.literal(decay),
        "filter_gain": precision.literal(gain),
    }
    data = const_array(f"{prefix}_beta", controller.manifold.beta, precision, "beta_1..beta_n of Eq. (2)")
    data += const_array(f"{prefix}_alphas", controller.manifold.alphas, precision, "alpha_1..alpha_n of Eq. (3)")
    baseline = Baseline(
        "Feng, Han and Yu's full-order sliding mode controller",
        "Feng, Han, Yu, Automatica 50 (2014)",
        FENG,
        f"    {prefix}_real memory[3]; /* x_n' estimator: seen, previous x_n, previous estimate */\n"
        f"    {prefix}_real u_n;       /* the filter u_n' + T u_n = v */",
        (*MEMORY_NAMES, "u_n"),
        lambda v: [v[0:3], v[3]],
        frozenset({"sign", "sig"}),
        needs_derivative=True,
    )
    return baseline, values, data


def _linear_smc(
    controller: LinearSlidingModeController, precision: Precision, prefix: str
) -> tuple[Baseline, dict[str, str], str]:
    config = config_of(controller)
    values = {
        "K": precision.literal(config["K"]),
        "q": precision.literal(config["q"]),
        "layer": precision.literal(controller.boundary_layer or 0.0),
    }
    baseline = Baseline(
        "the linear sliding mode controller",
        "Utkin (1977), Slotine and Li (1991), boundary layer of Slotine and Sastry (1983)",
        LINEAR_SMC,
        "",
        (),
        lambda v: [],
        frozenset({"sign", "min", "max"}),
        needs_surface=True,
    )
    return baseline, values, _surface(controller, precision, prefix)


def _ntsm(controller: NonsingularTSMController, precision: Precision, prefix: str) -> tuple[Baseline, dict[str, str], str]:
    config = config_of(controller)
    values = {
        "beta": precision.literal(config["beta"]),
        "ratio": precision.literal(float(controller.ratio)),
        "K": precision.literal(config["K"]),
        "two": precision.literal(2.0),
    }
    baseline = Baseline(
        "the nonsingular terminal sliding mode controller",
        "Feng, Yu and Man, Automatica 38 (2002)",
        NTSM,
        "",
        (),
        lambda v: [],
        frozenset({"sign", "sig"}),
    )
    return baseline, values, ""


def _super_twisting(
    controller: SuperTwistingController, precision: Precision, prefix: str
) -> tuple[Baseline, dict[str, str], str]:
    config = config_of(controller)
    values = {"Ts": precision.literal(config["Ts"]), "k1": precision.literal(config["k1"]), "k2": precision.literal(config["k2"])}
    baseline = Baseline(
        "the super-twisting controller",
        "Levant, Int. J. Control 58 (1993)",
        SUPER_TWISTING,
        f"    {prefix}_real w; /* the integral term w' = -k2 sgn(s) */",
        ("w",),
        lambda v: [v[0]],
        frozenset({"sign", "sqrt_power"}),
        needs_surface=True,
    )
    return baseline, values, _surface(controller, precision, prefix)


def _surface(controller: LinearSlidingModeController | SuperTwistingController, precision: Precision, prefix: str) -> str:
    return const_array(f"{prefix}_c", controller.c, precision, "c_1..c_{n-1} of the surface s = x_n + sum c_i x_i")


BUILDERS = {
    FengFOTSMController: _feng,
    LinearSlidingModeController: _linear_smc,
    NonsingularTSMController: _ntsm,
    SuperTwistingController: _super_twisting,
}


def baseline_law(controller: KnownModelController, precision: Precision, prefix: str, frozen: bool) -> LawCode:
    """The C of one of the chain baselines (which have no weights: `frozen` changes nothing)."""
    baseline, values, data = BUILDERS[type(controller)](controller, precision, prefix)  # type: ignore[operator]
    require_state_names(controller, baseline.state_names)
    n = controller.n_states
    model, model_helpers = model_code(controller.model_f, controller.model_b, n, precision, prefix)
    helpers = set(baseline.helpers) | {"all_finite"} | model_helpers
    P = prefix.upper()
    parts = [precision.render(KNOWN_MODEL_FUNCTIONS, prefix, P=P)]
    if baseline.needs_derivative:
        parts.insert(0, precision.render(DERIVATIVE_TYPES + DERIVATIVE_FUNCTIONS + MANIFOLD_FUNCTIONS, prefix))
    parts += [data, model, precision.render(baseline.template, prefix, P=P, **values)]
    if baseline.needs_surface:
        parts.append(precision.render(LINEAR_SURFACE, prefix, P=P))
    exported, initial = state_values(controller)
    return LawCode(
        title=baseline.title,
        equations=baseline.equations,
        n_states=n,
        n_inputs=1,
        state_names=baseline.state_names,
        log_names=controller.log_names,
        exported_state=exported,
        initial_state=initial,
        header_types="",
        state_members=baseline.members,
        nest=baseline.nest,
        definitions="".join(parts),
        step=precision.render(KNOWN_MODEL_STEP, prefix, P=P),
        helpers=helpers,
    )

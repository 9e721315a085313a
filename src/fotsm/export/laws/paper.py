"""C of the paper's two laws (`fotsm.controllers.model_free`, `fotsm.controllers.model_based`,
and their shared part, `fotsm.controllers.adaptive`), on one FOTSM loop or several (joints).

One loop: the derivative estimate, s of Eq. (2), the features phi of Eq. (5), the weights'
Euler step of Eq. (9)/(29) (or, frozen, no step), then the model-free filter of Eqs. (23),
(28), or the model-based integrator and output of Eqs. (6)-(8). The design of a loop is a
`${p}_fotsm_design` of `const` data, its state a `${p}_fotsm_state` of the caller's struct.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fotsm.controllers.derivative import MEMORY_NAMES, LevantDifferentiator
from fotsm.controllers.paper.adaptive import AdaptiveFOTSMController
from fotsm.controllers.paper.model_based import ModelBasedController
from fotsm.controllers.paper.model_free import ModelFreeController
from fotsm.errors import ConfigurationError
from fotsm.export.laws.shared import (
    DERIVATIVE_FUNCTIONS,
    DERIVATIVE_TYPES,
    config_of,
    const_array,
    derivative_initialiser,
    require_state_names,
    state_values,
)
from fotsm.export.models import MODEL_INPUT, model_code
from fotsm.export.precision import Precision
from fotsm.export.program import LawCode
from fotsm.manifold.surface import FOTSMManifold
from fotsm.networks.rbf import RBFNetwork

LOOP_TYPES = """
/* The state of one FOTSM loop: the estimator's memory, the integrator u2 of Eq. (8) or the
 * filter u of Eq. (23), and the network's weights W (Eqs. 9, 29). */
typedef struct {
    ${p}_real memory[3]; /* x_n' estimator: seen, previous x_n, previous estimate */
    ${p}_real integral;  /* u2 (model-based) or the filtered u (model-free) */
    ${p}_real W[$nodes];
} ${p}_fotsm_state;
"""

LOOP_FUNCTIONS = """$derivative
/* The design of one FOTSM loop, as fotsm discretises it at Ts. */
typedef struct {
    ${p}_derivative_design derivative;
    $real gain;                     /* k + eta, Eqs. (8), (28) */
    $real rate;                     /* Ts / gamma, the Euler step of Eqs. (9), (29) */
    $real chi;                      /* the filter pole chi of Eq. (23) (model-free) */
    $real filter;                   /* exp(-chi Ts): Eq. (23) over one sample */
    const $real *beta;              /* beta_1..beta_n, Eq. (2) */
    const $real *alphas;            /* alpha_1..alpha_n, Eq. (3) */
    const $real *centres;           /* nu_i, row by row (l x (n + 1)), Eq. (5) */
    const $real *inv_two_width_sq;  /* 1 / (2 omega_i^2), Eq. (5) */
} ${p}_fotsm_design;
/* phi_i(y) = exp(-|y - nu_i|^2 / (2 omega_i^2)), Eq. (5). */
static void ${p}_gaussian_features(const ${p}_fotsm_design *d, const $real *y, $real *phi)
{
    size_t dim = ${P}_LOOP_ORDER + 1;
    size_t i;
    size_t j;
    for (i = 0; i < ${P}_LOOP_NODES; ++i) {
        $real distance_sq = $zero;
        for (j = 0; j < dim; ++j) {
            $real delta = y[j] - d->centres[i * dim + j];
            distance_sq += delta * delta;
        }
        phi[i] = $exp(-distance_sq * d->inv_two_width_sq[i]);
    }
}

/* $adapt_doc; returns W^T phi. */
static $real ${p}_adapt_weights(const ${p}_fotsm_design *d, $real *W, const $real *phi, $real s)
{
    $real output = $zero;
    size_t i;
$adapt_declare    for (i = 0; i < ${P}_LOOP_NODES; ++i) {
$adapt_line        output += W[i] * phi[i];
    }
    return output;
}

/* The part both laws share: x_n', s (Eq. 2), phi (Eq. 5) and W (Eq. 9 / 29); returns s. */
static $real ${p}_adaptive_update(const ${p}_fotsm_design *d, const $real *x, ${p}_fotsm_state *loop,
                                  $real *terms, $real *output)
{
    $real y[${P}_LOOP_ORDER + 1];
    $real phi[${P}_LOOP_NODES];
    size_t n = ${P}_LOOP_ORDER;
    size_t i;
    $real xn_dot = ${p}_estimate_derivative(&d->derivative, x[n - 1], loop->memory);
    $real s;
    *terms = ${p}_manifold_terms(x, d->beta, d->alphas, n);
    s = xn_dot + *terms; /* Eq. (2) */
    for (i = 0; i < n; ++i) {
        y[i] = x[i];
    }
    y[n] = xn_dot;
    ${p}_gaussian_features(d, y, phi);                   /* Eq. (5) */
    *output = ${p}_adapt_weights(d, loop->W, phi, s);    /* Eqs. (9), (29) */
    return s;
}

/* Log s, W^T phi and |W|; the status of the control u. */
static int ${p}_finish_sample($real s, $real output, const ${p}_fotsm_state *loop, $real u, $real *log)
{
    $real norm_sq = $zero;
    size_t i;
    for (i = 0; i < ${P}_LOOP_NODES; ++i) {
        norm_sq += loop->W[i] * loop->W[i];
    }
    log[0] = s;
    log[1] = output;
    log[2] = $sqrt(norm_sq);
    return isfinite(u) ? ${P}_OK : ${P}_NONFINITE_CONTROL;
}
"""

MODEL_FREE_LOOP = """
/* One sample of the model-free law, Eqs. (23), (28), (29); z is the measured state. */
static int ${p}_model_free(const ${p}_fotsm_design *d, const $real *z, ${p}_fotsm_state *loop, $real *u, $real *log)
{
    $real terms;
    $real output;
    $real s;
    $real tau;
    $real a;
    if (!${p}_all_finite(z, ${P}_LOOP_ORDER)) {
        return ${P}_NONFINITE_INPUT;
    }
    s = ${p}_adaptive_update(d, z, loop, &terms, &output);
    tau = -d->gain * ${p}_sign(s) - output / d->chi;        /* Eq. (28) */
    a = d->filter;
    loop->integral = a * loop->integral + ($one - a) * tau; /* Eq. (23) */
    u[0] = loop->integral;
    return ${p}_finish_sample(s, output, loop, u[0], log);
}
"""

MODEL_BASED_LOOP = """
/* One sample of the model-based law, Eqs. (6)-(9); z = [x_1..x_n, f(t, x), b(t, x)]. */
static int ${p}_model_based(const ${p}_fotsm_design *d, const $real *z, ${p}_fotsm_state *loop, $real *u, $real *log)
{
    size_t n = ${P}_LOOP_ORDER;
    $real f;
    $real b;
    $real terms;
    $real output;
    $real s;
    $real u1;
    if (!${p}_all_finite(z, n + 2)) {
        return ${P}_NONFINITE_INPUT;
    }
    f = z[n];
    b = z[n + 1];
    if (b == $zero) {
        return ${P}_SINGULAR_INPUT_GAIN;
    }
    s = ${p}_adaptive_update(d, z, loop, &terms, &output);
    loop->integral += d->derivative.Ts * (-output - d->gain * ${p}_sign(s)); /* Eq. (8) */
    u1 = -f - terms;                          /* Eq. (7) */
    u[0] = (u1 + loop->integral) / b;         /* Eq. (6) */
    return ${p}_finish_sample(s, output, loop, u[0], log);
}
"""

MODEL_FREE_STEP = """    status = ${p}_model_free(&${p}_design[0], x, &next.loop[0], out, next.log);
"""

MODEL_BASED_STEP = (
    MODEL_INPUT
    + """    status = ${p}_model_based(&${p}_design[0], z, &next.loop[0], out, next.log);
"""
)


@dataclass(frozen=True)
class Loop:
    """One FOTSM loop's design, read from a controller's public parts and its config."""

    manifold: FOTSMManifold
    network: RBFNetwork
    Ts: float
    k_eta: float
    gamma: float
    chi: float
    derivative: object

    def discretised(self) -> tuple[float, float]:
        """(Ts / gamma, exp(-chi Ts)), computed as the controller computes them."""
        return self.Ts / self.gamma, float(np.exp(-self.chi * self.Ts))


def loop_state_names(nodes: int, integral: str) -> tuple[str, ...]:
    """The state names of one loop, as `adaptive_law_parts` names them."""
    return (*MEMORY_NAMES, integral, *(f"W{i}" for i in range(1, nodes + 1)))


def loops_code(loops: Sequence[Loop], precision: Precision, prefix: str, frozen: bool) -> tuple[str, str]:
    """(header types, C definitions) of the loops' designs and the shared loop functions."""
    nodes = {loop.network.n_nodes for loop in loops}
    orders = {loop.manifold.order for loop in loops}
    if len(nodes) > 1 or len(orders) > 1:
        raise ConfigurationError(
            f"C export needs the same network size and manifold order on every joint; got nodes {sorted(nodes)}, orders {sorted(orders)}"
        )
    adapt_doc = (
        "The weights stay as exported (frozen on the target)"
        if frozen
        else "One Euler step of Eq. (9)/(29), W <- W + (Ts / gamma) s phi"
    )
    adapt_line = "" if frozen else "        W[i] += d->rate * s * phi[i];\n"
    adapt_declare = "    (void)d;\n    (void)s;\n" if frozen else ""
    types = precision.render(LOOP_TYPES, prefix, nodes=str(nodes.pop()))
    data, entries = [], []
    for j, loop in enumerate(loops):
        centres, inv_two_width_sq = loop.network.packed()
        rate, decay = loop.discretised()
        arrays = {
            "beta": (loop.manifold.beta, "beta_1..beta_n of Eq. (2)"),
            "alphas": (loop.manifold.alphas, "the exponents alpha_1..alpha_n of Eq. (3)"),
            "centres": (centres, "the RBF centres nu_i, row by row, Eq. (5)"),
            "inv_two_width_sq": (inv_two_width_sq, "1 / (2 omega_i^2) of the RBF widths, Eq. (5)"),
        }
        label = f" (joint {j + 1})" if len(loops) > 1 else ""
        for key, (values, comment) in arrays.items():
            data.append(const_array(f"{prefix}_{key}{j}", values, precision, comment + label))
        entries.append(
            "    {" + f"{derivative_initialiser(loop.derivative, loop.Ts, precision)}, "
            f"{precision.literals([loop.k_eta, rate, loop.chi, decay])}, "
            + ", ".join(f"{prefix}_{key}{j}" for key in arrays)
            + "}"
        )
    sizes = precision.render(
        "\nenum { ${P}_LOOP_ORDER = $order, ${P}_LOOP_NODES = $nodes };\n",
        prefix,
        P=prefix.upper(),
        order=str(orders.pop()),
        nodes=str(loops[0].network.n_nodes),
    )
    functions = precision.render(
        LOOP_FUNCTIONS,
        prefix,
        P=prefix.upper(),
        derivative=precision.render(DERIVATIVE_TYPES + DERIVATIVE_FUNCTIONS, prefix),
        adapt_doc=adapt_doc,
        adapt_line=adapt_line,
        adapt_declare=adapt_declare,
    )
    designs = (
        f"\n/* The design of each loop. */\nstatic const {prefix}_fotsm_design {prefix}_design[{len(loops)}] = {{\n"
        + ",\n".join(entries)
        + "\n};\n"
    )
    return types, sizes + functions + "".join(data) + designs


def nest_loops(values: Sequence[float], n_loops: int, nodes: int) -> list[object]:
    """Flat loop states [memory, integral, W] * n_loops as the `loop` array's initialiser."""
    size = 4 + nodes
    blocks = [list(values[i * size : (i + 1) * size]) for i in range(n_loops)]
    return [[[b[0:3], b[3], b[4:]] for b in blocks]]


def controller_loop(controller: AdaptiveFOTSMController) -> Loop:
    """The loop design of one of the paper's single-input controllers (refused with a real-loop
    option the C does not implement: the regularised power, anti-windup, Levant's differentiator)."""
    config = config_of(controller)
    unsupported = [
        name
        for name, on in (
            ("regularization", controller.manifold.regularization is not None),
            ("anti_windup", config.get("anti_windup") is not None),
            ("derivative = LevantDifferentiator", isinstance(config["derivative"], LevantDifferentiator)),
        )
        if on
    ]
    if unsupported:
        raise ConfigurationError(
            f"C export does not implement the real-loop option(s) {', '.join(unsupported)} of {type(controller).__name__}; "
            "export the controller without them"
        )
    return Loop(
        controller.manifold,
        controller.network,
        float(config["Ts"]),
        float(config["k_eta"]),
        float(config["gamma"]),
        float(config.get("chi", 0.0)),
        config["derivative"],
    )


def paper_law(controller: AdaptiveFOTSMController, precision: Precision, prefix: str, frozen: bool) -> LawCode:
    """The C of a `ModelFreeController` or a `ModelBasedController`."""
    loop = controller_loop(controller)
    nodes, n = loop.network.n_nodes, loop.manifold.order
    model_based = isinstance(controller, ModelBasedController)
    names = loop_state_names(nodes, "u2" if model_based else "u_filter")
    require_state_names(controller, names)
    types, definitions = loops_code([loop], precision, prefix, frozen)
    helpers = {"sign", "sig", "all_finite"}
    if isinstance(controller, ModelBasedController):
        model, model_helpers = model_code(controller.model_f, controller.model_b, n, precision, prefix)
        helpers |= model_helpers
        definitions += model + precision.render(MODEL_BASED_LOOP, prefix, P=prefix.upper())
        step = precision.render(MODEL_BASED_STEP, prefix, P=prefix.upper())
        title, equations = "the model-based adaptive FOTSM controller", "Eqs. (6)-(9) of Cao et al. (2018)"
    else:
        definitions += precision.render(MODEL_FREE_LOOP, prefix, P=prefix.upper())
        step = precision.render(MODEL_FREE_STEP, prefix, P=prefix.upper())
        title, equations = "the model-free adaptive FOTSM controller", "Eqs. (23), (28), (29) of Cao et al. (2018)"
    exported, initial = state_values(controller)
    return LawCode(
        title=title,
        equations=equations,
        n_states=n,
        n_inputs=1,
        state_names=names,
        log_names=controller.log_names,
        exported_state=exported,
        initial_state=initial,
        header_types=types,
        state_members=f"    {prefix}_fotsm_state loop[1];",
        nest=lambda values: nest_loops(values, 1, nodes),
        definitions=definitions,
        step=step,
        helpers=helpers,
        reads_time=model_based,
        weights=tuple(i for i, key in enumerate(names) if key.startswith("W")),
    )


PAPER_CLASSES = (ModelFreeController, ModelBasedController)

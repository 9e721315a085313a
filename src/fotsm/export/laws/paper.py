"""C of the paper's two laws (`fotsm.controllers.model_free`, `fotsm.controllers.model_based`,
and their shared part, `fotsm.controllers.adaptive`), on one FOTSM loop or several (joints).

One loop: the derivative estimate, s of Eq. (2), the features phi of Eq. (5), the weights'
Euler step of Eq. (9)/(29) (or, frozen, no step), then the model-free filter of Eqs. (23),
(28), or the model-based integrator and output of Eqs. (6)-(8). The design of a loop is a
`${p}_fotsm_design` of `const` data, its state a `${p}_fotsm_state` of the caller's struct.

The real-loop options (`fotsm.controllers.paper.adaptive.OPTIONS`) are branches of the
templates, emitted only when the controller uses them: Levant's differentiator (its stages in
the design, its z_0..z_r in the loop's state, after W, as the law's state holds them), the
regularised power (the width in the design) and the anti-windup of the integrator or filter.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from string import Template

import numpy as np

from fotsm.controllers.anti_windup import AntiWindup
from fotsm.controllers.derivative import MEMORY_NAMES, DerivativeEstimator, LevantDifferentiator
from fotsm.controllers.paper.adaptive import AdaptiveFOTSMController
from fotsm.controllers.paper.model_based import ModelBasedController
from fotsm.controllers.paper.model_free import ModelFreeController
from fotsm.errors import ConfigurationError
from fotsm.export.laws.shared import (
    ANTI_WINDUP_FUNCTIONS,
    ANTI_WINDUP_TYPES,
    DERIVATIVE_FUNCTIONS,
    DERIVATIVE_TYPES,
    LEVANT_FUNCTIONS,
    MANIFOLD_FUNCTIONS,
    REGULARISED_FUNCTIONS,
    anti_windup_initialiser,
    config_of,
    const_array,
    derivative_initialiser,
    option_values,
    require_state_names,
    state_values,
)
from fotsm.export.models import MODEL_INPUT, model_code
from fotsm.transpile.precision import Precision
from fotsm.export.program import LawCode
from fotsm.manifold.surface import FOTSMManifold
from fotsm.networks.rbf import RBFNetwork

LOOP_TYPES = """
/* The state of one FOTSM loop: the estimator's memory, the integrator u2 of Eq. (8) or the
 * filter u of Eq. (23), and the network's weights W (Eqs. 9, 29)$levant_doc. */
typedef struct {
    ${p}_real memory[3]; /* x_n' estimator: seen, previous x_n, previous estimate */
    ${p}_real integral;  /* u2 (model-based) or the filtered u (model-free) */
    ${p}_real W[$nodes];
$levant_member} ${p}_fotsm_state;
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
$design_options} ${p}_fotsm_design;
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
    $real xn_dot = $estimate;
    $real s;
    *terms = $terms;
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
$previous_declare    if (!${p}_all_finite(z, ${P}_LOOP_ORDER)) {
        return ${P}_NONFINITE_INPUT;
    }
    s = ${p}_adaptive_update(d, z, loop, &terms, &output);
    tau = -d->gain * ${p}_sign(s) - output / d->chi;        /* Eq. (28) */
    a = d->filter;
$previous_save    loop->integral = a * loop->integral + ($one - a) * tau; /* Eq. (23) */
$free_output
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
$previous_declare    if (!${p}_all_finite(z, n + 2)) {
        return ${P}_NONFINITE_INPUT;
    }
    f = z[n];
    b = z[n + 1];
    if (b == $zero) {
        return ${P}_SINGULAR_INPUT_GAIN;
    }
    s = ${p}_adaptive_update(d, z, loop, &terms, &output);
$previous_save    loop->integral += d->derivative.Ts * (-output - d->gain * ${p}_sign(s)); /* Eq. (8) */
    u1 = -f - terms;                          /* Eq. (7) */
$based_output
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
    derivative: DerivativeEstimator
    anti_windup: AntiWindup | None = None

    def discretised(self) -> tuple[float, float]:
        """(Ts / gamma, exp(-chi Ts)), computed as the controller computes them."""
        return self.Ts / self.gamma, float(np.exp(-self.chi * self.Ts))

    @property
    def levant_order(self) -> int:
        """The order r of a Levant differentiator (its state z_0..z_r), 0 for the differences."""
        return self.derivative.order if isinstance(self.derivative, LevantDifferentiator) else 0


@dataclass(frozen=True)
class Options:
    """The real-loop options the loops' C carries: Levant's order (0: none), whether the
    regularised power and the anti-windup are emitted."""

    levant_order: int
    regularised: bool
    anti_windup: bool

    @classmethod
    def of(cls, loops: Sequence[Loop]) -> Options:
        """The options of `loops`, which must share Levant's order and the anti-windup (a
        field of the one loop state and design type)."""
        shared = {(loop.levant_order, loop.anti_windup is not None) for loop in loops}
        if len(shared) > 1:
            raise ConfigurationError(
                "C export needs the same derivative estimator order and anti-windup on every joint; got "
                + ", ".join(f"Levant order {r or 'none'} with anti-windup {'on' if on else 'off'}" for r, on in sorted(shared))
            )
        (levant_order, anti_windup) = shared.pop()
        return cls(levant_order, any(loop.manifold.width > 0 for loop in loops), anti_windup)

    @property
    def levant_size(self) -> int:
        """The entries z_0..z_r of the loop's state (0 without Levant)."""
        return self.levant_order + 1 if self.levant_order else 0

    def loop_values(self, prefix: str) -> dict[str, str]:
        """The template values of the loop functions (the state, the design, the estimate and s)."""
        levant, regularised, windup = self.levant_order > 0, self.regularised, self.anti_windup
        design = (
            (
                "    $real width;                    /* the regularisation width of the powers (0: exact) */\n"
                if regularised
                else ""
            )
            + ("    const $real *levant_stages;     /* Levant's c_0..c_r, then the exponents p_0..p_{r-1} */\n" if levant else "")
            + (f"    {prefix}_anti_windup anti_windup;        /* the limits of the integrator or filter */\n" if windup else "")
        )
        return {
            "design_options": design,
            "estimate": "${p}_levant_derivative(&d->derivative, d->levant_stages, x[n - 1], loop->memory, loop->levant_z)"
            if levant
            else "${p}_estimate_derivative(&d->derivative, x[n - 1], loop->memory)",
            "terms": "${p}_regularised_terms(x, d->beta, d->alphas, d->width, n)"
            if regularised
            else "${p}_manifold_terms(x, d->beta, d->alphas, n)",
        }

    def law_values(self) -> dict[str, str]:
        """The template values of the model-free and model-based loops (the integrator's output)."""
        windup = self.anti_windup
        return {
            "previous_declare": "    $real previous;\n" if windup else "",
            "previous_save": "    previous = loop->integral;\n" if windup else "",
            "free_output": "    u[0] = ${p}_limit_integrator(&d->anti_windup, previous, &loop->integral, $zero, $one); /* Eq. (23), limited */"
            if windup
            else "    u[0] = loop->integral;",
            "based_output": "    u[0] = ${p}_limit_integrator(&d->anti_windup, previous, &loop->integral, u1 / b, $one / b); /* Eq. (6), limited */"
            if windup
            else "    u[0] = (u1 + loop->integral) / b;         /* Eq. (6) */",
        }

    @property
    def helpers(self) -> set[str]:
        """The helpers the options call besides the loops' own."""
        return {"min", "max"} if self.anti_windup else set()


def loop_law(template: str, options: Options, precision: Precision, prefix: str) -> str:
    """`MODEL_FREE_LOOP` or `MODEL_BASED_LOOP` with the options' output branch."""
    filled = Template(template).safe_substitute(options.law_values())
    return precision.render(filled, prefix, P=prefix.upper())


def loop_state_names(nodes: int, integral: str, levant_size: int = 0) -> tuple[str, ...]:
    """The state names of one loop, as `adaptive_law_parts` names them."""
    return (*MEMORY_NAMES, integral, *(f"W{i}" for i in range(1, nodes + 1)), *(f"levant_z{i}" for i in range(levant_size)))


def loops_code(loops: Sequence[Loop], precision: Precision, prefix: str, frozen: bool) -> tuple[str, str, Options]:
    """(header types, C definitions, the options) of the loops' designs and the shared loop
    functions."""
    nodes = {loop.network.n_nodes for loop in loops}
    orders = {loop.manifold.order for loop in loops}
    if len(nodes) > 1 or len(orders) > 1:
        raise ConfigurationError(
            f"C export needs the same network size and manifold order on every joint; got nodes {sorted(nodes)}, orders {sorted(orders)}"
        )
    options = Options.of(loops)
    adapt_doc = (
        "The weights stay as exported (frozen on the target)"
        if frozen
        else "One Euler step of Eq. (9)/(29), W <- W + (Ts / gamma) s phi"
    )
    adapt_line = "" if frozen else "        W[i] += d->rate * s * phi[i];\n"
    adapt_declare = "    (void)d;\n    (void)s;\n" if frozen else ""
    levant_member = f"    ${{p}}_real levant_z[{options.levant_size}]; /* Levant's z_0..z_r */\n" if options.levant_order else ""
    types = precision.render(
        LOOP_TYPES + (ANTI_WINDUP_TYPES if options.anti_windup else ""),
        prefix,
        nodes=str(nodes.pop()),
        levant_member=Template(levant_member).safe_substitute(p=prefix),
        levant_doc=", then Levant's z_0..z_r" if options.levant_order else "",
        **option_values(precision),
    )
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
        if isinstance(loop.derivative, LevantDifferentiator):  # on every loop or none: `Options.of`
            arrays["levant_stages"] = (loop.derivative.stages(), "Levant's c_0..c_r and exponents p_0..p_{r-1}")
        label = f" (joint {j + 1})" if len(loops) > 1 else ""
        for key, (values, comment) in arrays.items():
            data.append(const_array(f"{prefix}_{key}{j}", values, precision, comment + label))
        fields = [f"{prefix}_{key}{j}" for key in arrays]
        if options.regularised:
            fields.insert(4, precision.literal(loop.manifold.width))
        if loop.anti_windup is not None:
            fields.append(anti_windup_initialiser(loop.anti_windup, loop.Ts, precision))
        entries.append(
            "    {" + f"{derivative_initialiser(loop.derivative, loop.Ts, precision)}, "
            f"{precision.literals([loop.k_eta, rate, loop.chi, decay])}, " + ", ".join(fields) + "}"
        )
    sizes = precision.render(
        "\nenum { ${P}_LOOP_ORDER = $order, ${P}_LOOP_NODES = $nodes$levant };\n",
        prefix,
        P=prefix.upper(),
        order=str(orders.pop()),
        nodes=str(loops[0].network.n_nodes),
        levant=f", {prefix.upper()}_LEVANT_ORDER = {options.levant_order}" if options.levant_order else "",
    )
    estimator = LEVANT_FUNCTIONS if options.levant_order else DERIVATIVE_FUNCTIONS
    option_functions = (REGULARISED_FUNCTIONS if options.regularised else "") + (
        ANTI_WINDUP_FUNCTIONS if options.anti_windup else ""
    )
    functions = precision.render(
        Template(LOOP_FUNCTIONS).safe_substitute(options.loop_values(prefix)),
        prefix,
        P=prefix.upper(),
        derivative=precision.render(
            DERIVATIVE_TYPES + estimator + MANIFOLD_FUNCTIONS + option_functions,
            prefix,
            P=prefix.upper(),
            **option_values(precision),
        ),
        adapt_doc=adapt_doc,
        adapt_line=adapt_line,
        adapt_declare=adapt_declare,
    )
    designs = (
        f"\n/* The design of each loop. */\nstatic const {prefix}_fotsm_design {prefix}_design[{len(loops)}] = {{\n"
        + ",\n".join(entries)
        + "\n};\n"
    )
    return types, sizes + functions + "".join(data) + designs, options


def nest_loops(values: Sequence[float], n_loops: int, nodes: int, levant_size: int = 0) -> list[object]:
    """Flat loop states [memory, integral, W, Levant's z] * n_loops as the `loop` array's initialiser."""
    size = 4 + nodes + levant_size
    blocks = [list(values[i * size : (i + 1) * size]) for i in range(n_loops)]
    return [[[b[0:3], b[3], b[4 : 4 + nodes]] + ([b[4 + nodes :]] if levant_size else []) for b in blocks]]


def controller_loop(controller: AdaptiveFOTSMController) -> Loop:
    """The loop design of one of the paper's single-input controllers, real-loop options included."""
    config = config_of(controller)
    return Loop(
        controller.manifold,
        controller.network,
        float(config["Ts"]),
        float(config["k_eta"]),
        float(config["gamma"]),
        float(config.get("chi", 0.0)),
        config["derivative"],
        config.get("anti_windup"),
    )


def paper_law(controller: AdaptiveFOTSMController, precision: Precision, prefix: str, frozen: bool) -> LawCode:
    """The C of a `ModelFreeController` or a `ModelBasedController`."""
    loop = controller_loop(controller)
    nodes, n = loop.network.n_nodes, loop.manifold.order
    model_based = isinstance(controller, ModelBasedController)
    types, definitions, options = loops_code([loop], precision, prefix, frozen)
    names = loop_state_names(nodes, "u2" if model_based else "u_filter", options.levant_size)
    require_state_names(controller, names)
    helpers = {"sign", "sig", "all_finite"} | options.helpers
    if isinstance(controller, ModelBasedController):
        model, model_helpers = model_code(controller.model_f, controller.model_b, n, precision, prefix)
        helpers |= model_helpers
        definitions += model + loop_law(MODEL_BASED_LOOP, options, precision, prefix)
        step = precision.render(MODEL_BASED_STEP, prefix, P=prefix.upper())
        title, equations = "the model-based adaptive FOTSM controller", "Eqs. (6)-(9) of Cao et al. (2018)"
    else:
        definitions += loop_law(MODEL_FREE_LOOP, options, precision, prefix)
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
        nest=lambda values: nest_loops(values, 1, nodes, options.levant_size),
        definitions=definitions,
        step=step,
        helpers=helpers,
        reads_time=model_based,
        weights=tuple(i for i, key in enumerate(names) if key.startswith("W")),
    )


PAPER_CLASSES = (ModelFreeController, ModelBasedController)

"""C of the joint-space laws of Remark 7 (`fotsm.controllers.joint.multi_joint`): the tracking
errors of every joint against the reference q_d(t) (`fotsm.controllers.joint.tracking`, with
the reference's terms as `fotsm.signals` evaluates them), then the paper's loop
(`fotsm.export.laws.paper`) on each joint's errors: the model-free one (decentralised), or the
model-based one on the chain e_i'' = v_i with the nominal manipulator model mapping v to the
torque, tau = g + M v (`fotsm.export.manipulator_model`).
"""

from __future__ import annotations

import math

from fotsm.controllers.joint.multi_joint import (
    MultiJointFOTSM,
    MultiJointModelBasedController,
)
from fotsm.controllers.joint.tracking import per_joint
from fotsm.export.laws.paper import (
    MODEL_BASED_LOOP,
    MODEL_FREE_LOOP,
    Loop,
    loop_law,
    loop_state_names,
    loops_code,
    nest_loops,
)
from fotsm.export.laws.shared import config_of, require_state_names, state_values
from fotsm.export.manipulator_model import manipulator_model_code
from fotsm.transpile.precision import Precision
from fotsm.export.program import LawCode
from fotsm.signals import CONSTANT, EXPONENTIAL, MOVE, QUINTIC, SINUSOID

REFERENCE = """
/* One term of a reference component (fotsm.signals): kind and three coefficients. */
typedef struct {
    int kind; /* $constant: c; $exponential: a e^{b t}; $sinusoid: a sin(b t + c); $move: a p((t - b) / c) */
    $real a;
    $real b;
    $real c;
} ${p}_term;

/* The reference q_d(t): the terms of joint i are ${p}_terms[${p}_term_start[i] .. ${p}_term_start[i + 1]). */
static const ${p}_term ${p}_terms[$n_terms] = {
$terms
};
static const size_t ${p}_term_start[$n_starts] = {$starts};
/* p(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 by power of tau: the minimum-jerk move */
static const $real ${p}_quintic[6] = {$quintic};

/* The order-th derivative of the minimum-jerk quintic p at tau in [0, 1]. */
static $real ${p}_quintic_derivative($real tau, unsigned int order)
{
    $real total = $zero;
    unsigned int power;
    unsigned int j;
    for (power = order; power < 6u; ++power) {
        $real factor = $one;
        for (j = 0; j < order; ++j) {
            factor *= ($real)(power - j);
        }
        total += ${p}_quintic[power] * factor * ${p}_ipow(tau, power - order);
    }
    return total;
}

/* The order-th time derivative of one term at t. */
static $real ${p}_term_derivative(const ${p}_term *term, $real t, unsigned int order)
{
    $real tau;
    if (term->kind == $constant) {
        return order == 0u ? term->a : $zero;
    }
    if (term->kind == $exponential) {
        return term->a * ${p}_ipow(term->b, order) * $exp(term->b * t);
    }
    if (term->kind == $sinusoid) {
        return term->a * ${p}_ipow(term->b, order) * $sin(term->b * t + term->c + $half_pi * ($real)order);
    }
    tau = (t - term->b) / term->c;
    if (tau <= $zero) {
        return $zero;
    }
    if (tau >= $one) {
        return order == 0u ? term->a : $zero;
    }
    return term->a * ${p}_quintic_derivative(tau, order) / ${p}_ipow(term->c, order);
}

/* The order-th derivative at t of joint i's reference q_d,i. */
static $real ${p}_reference(size_t i, $real t, unsigned int order)
{
    $real total = $zero;
    size_t j;
    for (j = ${p}_term_start[i]; j < ${p}_term_start[i + 1]; ++j) {
        total += ${p}_term_derivative(&${p}_terms[j], t, order);
    }
    return total;
}
"""

ERRORS = """    /* The tracking errors, joint by joint: z[r i + k] = q_i^(k) - q_d,i^(k)(t). */
    size_t k;
    for (i = 0; i < ${P}_JOINTS; ++i) {
        for (k = 0; k < ${P}_ORDER; ++k) {
            z[${P}_ORDER * i + k] = x[k * ${P}_JOINTS + i] - ${p}_reference(i, t, (unsigned int)k);
        }
    }
"""

STEP = """    ${p}_real z[${P}_N_STATES];
$errors    status = ${P}_OK;
    for (i = 0; i < ${P}_JOINTS && status == ${P}_OK; ++i) {
        status = ${p}_model_free(&${p}_design[i], &z[${P}_ORDER * i], &next.loop[i], &out[i], &next.log[3 * i]);
    }
"""

MODEL_BASED_STEP = """    /* z = [errors (2m), q_d'' (m), g = h + M q_d'' (m), M (m x m)] of the nominal model. */
    ${p}_real z[4 * ${P}_JOINTS + ${P}_JOINTS * ${P}_JOINTS];
    ${p}_real *acceleration = &z[2 * ${P}_JOINTS];
    ${p}_real *feedforward = &z[3 * ${P}_JOINTS];
    ${p}_real *inertia = &z[4 * ${P}_JOINTS];
    ${p}_real virtual_control[${P}_JOINTS];
    size_t j;
$errors    for (i = 0; i < ${P}_JOINTS; ++i) {
        acceleration[i] = ${p}_reference(i, t, 2u);
    }
    ${p}_mass_matrix(t, x, inertia);
    ${p}_bias_torques(t, x, &x[${P}_JOINTS], feedforward);
    for (i = 0; i < ${P}_JOINTS; ++i) {
        for (j = 0; j < ${P}_JOINTS; ++j) {
            feedforward[i] += inertia[i * ${P}_JOINTS + j] * acceleration[j];
        }
    }
    status = ${p}_all_finite(z, 4 * ${P}_JOINTS + ${P}_JOINTS * ${P}_JOINTS) ? ${P}_OK : ${P}_NONFINITE_INPUT;
    /* Eqs. (7)-(9) per joint on the chain e_i'' = v_i (f = 0, b = 1), then Eq. (6): tau = g + M v. */
    for (i = 0; i < ${P}_JOINTS && status == ${P}_OK; ++i) {
        ${p}_real chain[4];
        chain[0] = z[2 * i];
        chain[1] = z[2 * i + 1];
        chain[2] = $zero;
        chain[3] = $one;
        status = ${p}_model_based(&${p}_design[i], chain, &next.loop[i], &virtual_control[i], &next.log[3 * i]);
    }
    for (i = 0; i < ${P}_JOINTS && status == ${P}_OK; ++i) {
        ${p}_real total = feedforward[i];
        for (j = 0; j < ${P}_JOINTS; ++j) {
            total += inertia[i * ${P}_JOINTS + j] * virtual_control[j];
        }
        out[i] = total;
    }
    for (i = 0; i < ${P}_JOINTS && status == ${P}_OK; ++i) {
        if (!isfinite(out[i])) {
            status = ${P}_NONFINITE_CONTROL;
        }
    }
"""


def joint_law(controller: MultiJointFOTSM, precision: Precision, prefix: str, frozen: bool) -> LawCode:
    """The C of a `DecentralisedModelFreeController` or a `MultiJointModelBasedController`."""
    config = config_of(controller)
    m, r = controller.n_joints, controller.order
    model_based = isinstance(controller, MultiJointModelBasedController)
    values = {key: per_joint(key, config.get(key, 0.0), m) for key in ("k_eta", "gamma", "chi", "derivative")}
    loops = [
        Loop(
            controller.manifolds[i],
            controller.networks[i],
            float(config["Ts"]),
            float(values["k_eta"][i]),
            float(values["gamma"][i]),
            float(values["chi"][i]),
            values["derivative"][i],
        )
        for i in range(m)
    ]
    nodes = controller.networks[0].n_nodes
    integral = "u2" if model_based else "u_filter"
    types, definitions, options = loops_code(loops, precision, prefix, frozen)
    names = tuple(f"{name}{i}" for i in range(1, m + 1) for name in loop_state_names(nodes, integral, options.levant_size))
    require_state_names(controller, names)
    P = prefix.upper()
    errors = precision.render(ERRORS, prefix, P=P)
    if isinstance(controller, MultiJointModelBasedController):
        law = manipulator_model_code(controller.model, precision, prefix) + loop_law(MODEL_BASED_LOOP, options, precision, prefix)
        step = precision.render(MODEL_BASED_STEP, prefix, P=P, errors=errors)
        title = "the multi-joint model-based FOTSM controller"
        equations = "Eqs. (6)-(9) of Cao et al. (2018) per joint with a nominal manipulator model (Remark 7)"
    else:
        law = loop_law(MODEL_FREE_LOOP, options, precision, prefix)
        step = precision.render(STEP, prefix, P=P, errors=errors)
        title = "the decentralised joint-space model-free FOTSM controller"
        equations = "Eqs. (23), (28), (29) of Cao et al. (2018) on each joint's tracking errors (Remark 7)"
    exported, initial = state_values(controller)
    return LawCode(
        title=title,
        equations=equations,
        n_states=m * r,
        n_inputs=m,
        state_names=names,
        log_names=controller.log_names,
        exported_state=exported,
        initial_state=initial,
        header_types=types,
        state_members=f"    {prefix}_fotsm_state loop[{m}];",
        nest=lambda v: nest_loops(v, m, nodes, options.levant_size),
        definitions=f"\nenum {{ {P}_JOINTS = {m}, {P}_ORDER = {r} }};\n"
        + definitions
        + reference_code(controller, precision, prefix)
        + law,
        step=step,
        helpers={"sign", "sig", "all_finite", "ipow"} | options.helpers,
        weights=tuple(i for i, key in enumerate(names) if key.startswith("W")),
    )


def reference_code(controller: MultiJointFOTSM, precision: Precision, prefix: str) -> str:
    """The C of the controller's reference q_d(t): its terms, and their derivatives."""
    terms, starts = [], [0]
    for component in controller.reference.components:
        for kind, a, b, c in component.terms:
            terms.append("    {" + f"{int(kind)}, {precision.literals([a, b, c])}" + "}")
        starts.append(len(terms))
    return precision.render(
        REFERENCE,
        prefix,
        n_terms=str(max(len(terms), 1)),
        terms=",\n".join(terms) or "    {0, 0, 0, 0}",
        n_starts=str(len(starts)),
        starts=", ".join(f"{s}u" for s in starts),
        quintic=precision.literals(QUINTIC),
        constant=str(CONSTANT),
        exponential=str(EXPONENTIAL),
        sinusoid=str(SINUSOID),
        move=str(MOVE),
        half_pi=precision.literal(0.5 * math.pi),
    )

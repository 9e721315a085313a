"""C of the decentralised joint-space model-free law (`fotsm.controllers.multi_joint`, Remark 7):
the tracking errors of every joint against the reference q_d(t) (`fotsm.controllers.tracking`,
with the reference's terms as `fotsm.signals` evaluates them), then the paper's model-free loop
(`fotsm.export.laws.paper`) on each joint's errors.
"""

from __future__ import annotations

import math

from fotsm.controllers.joint.multi_joint import DecentralisedModelFreeController
from fotsm.controllers.joint.tracking import per_joint
from fotsm.export.laws.paper import (
    MODEL_FREE_LOOP,
    Loop,
    loop_state_names,
    loops_code,
    nest_loops,
)
from fotsm.export.laws.shared import config_of, require_state_names, state_values
from fotsm.export.precision import Precision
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

STEP = """    /* The tracking errors, joint by joint: z[r i + k] = q_i^(k) - q_d,i^(k)(t). */
    ${p}_real z[${P}_N_STATES];
    size_t k;
    for (i = 0; i < ${P}_JOINTS; ++i) {
        for (k = 0; k < ${P}_ORDER; ++k) {
            z[${P}_ORDER * i + k] = x[k * ${P}_JOINTS + i] - ${p}_reference(i, t, (unsigned int)k);
        }
    }
    status = ${P}_OK;
    for (i = 0; i < ${P}_JOINTS && status == ${P}_OK; ++i) {
        status = ${p}_model_free(&${p}_design[i], &z[${P}_ORDER * i], &next.loop[i], &out[i], &next.log[3 * i]);
    }
"""


def decentralised_law(controller: DecentralisedModelFreeController, precision: Precision, prefix: str, frozen: bool) -> LawCode:
    """The C of a `DecentralisedModelFreeController`."""
    config = config_of(controller)
    m, r = controller.n_joints, controller.order
    values = {key: per_joint(key, config[key], m) for key in ("k_eta", "gamma", "chi")}
    loops = [
        Loop(controller.manifolds[i], controller.networks[i], float(config["Ts"]), float(values["k_eta"][i]),
             float(values["gamma"][i]), float(values["chi"][i]), config["derivative"])
        for i in range(m)
    ]
    nodes = controller.networks[0].n_nodes
    names = tuple(f"{name}{i}" for i in range(1, m + 1) for name in loop_state_names(nodes, "u_filter"))
    require_state_names(controller, names)
    types, definitions = loops_code(loops, precision, prefix, frozen)
    P = prefix.upper()
    terms, starts = [], [0]
    for component in controller.reference.components:
        for kind, a, b, c in component.terms:
            terms.append("    {" + f"{int(kind)}, {precision.literals([a, b, c])}" + "}")
        starts.append(len(terms))
    reference = precision.render(
        REFERENCE, prefix, n_terms=str(max(len(terms), 1)), terms=",\n".join(terms) or "    {0, 0, 0, 0}",
        n_starts=str(len(starts)), starts=", ".join(f"{s}u" for s in starts), quintic=precision.literals(QUINTIC),
        constant=str(CONSTANT), exponential=str(EXPONENTIAL), sinusoid=str(SINUSOID), move=str(MOVE),
        half_pi=precision.literal(0.5 * math.pi),
    )
    sizes = f"\nenum {{ {P}_JOINTS = {m}, {P}_ORDER = {r} }};\n"
    exported, initial = state_values(controller)
    return LawCode(
        title="the decentralised joint-space model-free FOTSM controller",
        equations="Eqs. (23), (28), (29) of Cao et al. (2018) on each joint's tracking errors (Remark 7)",
        n_states=m * r, n_inputs=m, state_names=names, log_names=controller.log_names, exported_state=exported,
        initial_state=initial, header_types=types, state_members=f"    {prefix}_fotsm_state loop[{m}];",
        nest=lambda v: nest_loops(v, m, nodes),
        definitions=sizes + definitions + reference + precision.render(MODEL_FREE_LOOP, prefix, P=P),
        step=precision.render(STEP, prefix, P=P), helpers={"sign", "sig", "all_finite", "ipow"},
        weights=tuple(i for i, key in enumerate(names) if key.startswith("W")),
    )

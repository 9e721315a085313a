"""The robust full-order terminal sliding mode controller of Feng, Han and Yu, "Chattering free
full-order sliding-mode control", Automatica 50 (2014) 1310-1314: the paper's reference [20].

On the manifold s of Eq. (2), with f and b known and a priori bounds $|\\dot d| \\le k_d$ and
$T|d| \\le k_T$:

$$u = b^{-1}(u_{eq} + u_n),\\qquad u_{eq} = -f - \\sum_i \\beta_i \\operatorname{sig}^{\\alpha_i}(x_i),$$
$$\\dot u_n + T u_n = v,\\qquad v = -(k_d + k_T + \\eta)\\operatorname{sgn}(s),\\qquad \\eta > 0.$$

Why the bounds: the plant gives $s = d + u_n$, so $\\dot s = \\dot d + T d - T s + v$ and
$s\\dot s \\le -\\eta|s| - T s^2$: s reaches 0 in finite time, then x (Remark 1); u is the
output of a low-pass filter, so it is continuous.

Checked against the paper (Cao et al. 2018): its Section 3 says [20] needs f, b and "the upper
bounds of d and d'", which this form uses as $k_d$ and $k_T$; the bound $T|d| \\le k_T$ fits a
filter written with T as its pole ($\\dot u_n + T u_n = v$), not as its time constant. With
T = 0 the filter is the integrator of the paper's Eq. (8), without the network: the paper's
model-based law replaces $k_d$ by its estimate $\\hat W^T\\varphi$ of $\\dot d$. Doubt: this form
is restated from the paper and its citers; the 2014 text itself was not at hand to compare.

Discretisation, as the paper's model-free law (`model_free`): at each sample estimate
$\\dot x_n$, form s, then advance the filter exactly over one sample with v held,
$u_{n,k} = a\\,u_{n,k-1} + (1 - a)\\,v_k/T$, $a = e^{-T T_s}$ ($T_s v_k$ for T = 0), and output
u: each sample uses its own measurement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fotsm._validation import non_negative, real_number
from fotsm.controllers.base import LawParts
from fotsm.controllers.baselines.known_model import (
    DISTURBANCE_BOUND,
    DISTURBANCE_RATE_BOUND,
    MODEL,
    KnownModelController,
    KnownModelDesign,
    model_input_status,
    set_control,
)
from fotsm.controllers.derivative import (
    ESTIMATOR,
    ESTIMATOR_SIZE,
    MEMORY,
    MEMORY_SIZE,
    DerivativeEstimator,
    estimator_fields,
    measured_sliding_variable,
)
from fotsm.controllers.fields import derivative, manifold, model_function, number, sample_period
from fotsm.kernels.functions import ScalarLike
from fotsm.kernels.jit import kernel
from fotsm.kernels.layout import Block, Layout
from fotsm.kernels.status import OK
from fotsm.kernels.switching import sgn
from fotsm.manifold.surface import FOTSMManifold

#: The law's parameters: n, Ts, the switching gain k_d + k_T + eta, the filter's e^{-T Ts} and
#: input gain, the derivative estimator's (mode, coefficient, initial), then the manifold.
PARAMS = Layout(
    "order",
    "Ts",
    "gain",
    "filter",
    "filter_gain",
    *ESTIMATOR.fields,
    blocks=(Block("beta", "order"), Block("alphas", "order")),
)
P_ORDER, P_TS, P_GAIN, P_FILTER, P_FILTER_GAIN, P_ESTIMATOR = PARAMS.offsets(
    "order", "Ts", "gain", "filter", "filter_gain", ESTIMATOR.fields[0]
)
HEADER = PARAMS.size
#: The law's state: the derivative estimator's memory, then u_n.
STATE = Layout(*MEMORY.fields, "u_n")
S_FILTER = STATE.offset("u_n")


@kernel
def feng_fotsm_law(t, z, params, state, work, u, log):  # type: ignore[no-untyped-def]
    """One sample of Feng, Han and Yu's law; z = [x_1..x_n, f(t, x), b(t, x)]."""
    n = int(params[P_ORDER])
    status = model_input_status(z, n)
    if status != OK:
        return status
    estimator = params[P_ESTIMATOR : P_ESTIMATOR + ESTIMATOR_SIZE]
    beta, alphas = params[HEADER : HEADER + n], params[HEADER + n : HEADER + 2 * n]
    _, terms, s = measured_sliding_variable(z[:n], state[:MEMORY_SIZE], params[P_TS], estimator, beta, alphas)
    v = -params[P_GAIN] * sgn(s)
    state[S_FILTER] = params[P_FILTER] * state[S_FILTER] + params[P_FILTER_GAIN] * v  # u_n' + T u_n = v
    log[0] = s
    log[1] = state[S_FILTER]
    return set_control(u, (-z[n] - terms + state[S_FILTER]) / z[n + 1])  # u = b^-1 (u_eq + u_n)


@dataclass(frozen=True)
class FengDesign(KnownModelDesign):
    """The design of Feng, Han and Yu's robust FOTSM law: the model and the disturbance bounds known."""

    manifold: FOTSMManifold = manifold(regularised=False)
    f: ScalarLike = model_function("f", "the model's f(t, x), cancelled by u_eq")
    b: ScalarLike = model_function("b", "the model's input gain b(t, x), inverted", default=1.0)
    T: float = number("the filter's pole T >= 0 of u_n' + T u_n = v (0: an integrator)", non_negative, unit="1/s")
    k_d: float = number("the a priori bound k_d >= sup|d'|", non_negative)
    k_T: float = number("the a priori bound k_T >= T sup|d|", non_negative)
    eta: float = number("the margin eta > 0 of the switching gain k_d + k_T + eta")
    Ts: float = sample_period()
    derivative: DerivativeEstimator = derivative(levant=False)
    initial_un: float = number("u_n(0), the filter's initial output", real_number, default=0.0)


class FengFOTSMController(KnownModelController[FengDesign]):
    """Feng, Han and Yu's robust FOTSM controller (Automatica 2014), at sample period Ts; its
    parameters are the fields of `FengDesign`: the `manifold` (Eq. 2), the model `f` and `b`,
    the filter pole `T`, the bounds `k_d` and `k_T`, the margin `eta`, the `derivative`
    estimator of x_n' and `initial_un`. The switching gain is k_d + k_T + eta.
    """

    design_type = FengDesign
    needs = (MODEL, DISTURBANCE_RATE_BOUND, DISTURBANCE_BOUND)
    law_name = "Feng, Han and Yu's law u = b^-1 (u_eq + u_n)"
    manifold: FOTSMManifold
    switching_gain: float

    def _assemble(self, design: FengDesign) -> tuple[LawParts, int]:
        period, pole = float(design.Ts), float(design.T)
        self.manifold = design.manifold
        self.switching_gain = float(design.k_d) + float(design.k_T) + float(design.eta)
        params = PARAMS.pack(
            order=design.manifold.order,
            Ts=period,
            gain=self.switching_gain,
            filter=math.exp(-pole * period),
            filter_gain=-math.expm1(-pole * period) / pole if pole > 0 else period,
            **estimator_fields(design.derivative, period),
            beta=design.manifold.beta,
            alphas=design.manifold.alphas,
        )
        return self._model_parts(
            design,
            law=feng_fotsm_law,
            layout=PARAMS,
            params=params,
            initial_state=STATE.pack(**dict.fromkeys(MEMORY.fields, 0.0), u_n=design.initial_un),
            log_names=("s", "u_n"),
            n_states=design.manifold.order,
        )

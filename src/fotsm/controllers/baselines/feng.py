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

from fotsm._validation import non_negative, positive, real_number
from fotsm.controllers.baselines.known_model import (
    DISTURBANCE_BOUND,
    DISTURBANCE_RATE_BOUND,
    MODEL,
    KnownModelController,
    model_input_status,
    set_control,
)
from fotsm.controllers.derivative import (
    ESTIMATOR,
    ESTIMATOR_SIZE,
    MEMORY,
    MEMORY_SIZE,
    BackwardDifference,
    DerivativeEstimator,
    estimator_fields,
    measured_sliding_variable,
)
from fotsm.errors import ConfigurationError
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


class FengFOTSMController(KnownModelController):
    """Feng, Han and Yu's robust FOTSM controller (Automatica 2014), at sample period Ts.

    Parameters: the `manifold` (Eq. 2), the model `f` and `b`, the filter pole `T` >= 0, the
    a priori bounds `k_d` >= sup|d'| and `k_T` >= T sup|d|, the margin `eta` > 0, the
    `derivative` estimator of x_n' and `initial_un` (u_n(0)). The switching gain is
    k_d + k_T + eta.
    """

    needs = (MODEL, DISTURBANCE_RATE_BOUND, DISTURBANCE_BOUND)
    law_name = "Feng, Han and Yu's law u = b^-1 (u_eq + u_n)"

    def __init__(
        self,
        manifold: FOTSMManifold,
        *,
        f: ScalarLike,
        b: ScalarLike = 1.0,
        T: float,
        k_d: float,
        k_T: float,
        eta: float,
        Ts: float,
        derivative: DerivativeEstimator = BackwardDifference(),
        initial_un: float = 0.0,
    ) -> None:
        if not isinstance(manifold, FOTSMManifold):
            raise ConfigurationError(f"manifold must be a FOTSMManifold; got {manifold!r}")
        period = positive("Ts", Ts)
        pole = non_negative("T", T)
        self.switching_gain = non_negative("k_d", k_d) + non_negative("k_T", k_T) + positive("eta", eta)
        params = PARAMS.pack(
            order=manifold.order,
            Ts=period,
            gain=self.switching_gain,
            filter=math.exp(-pole * period),
            filter_gain=-math.expm1(-pole * period) / pole if pole > 0 else period,
            **estimator_fields(derivative, period),
            beta=manifold.beta,
            alphas=manifold.alphas,
        )
        self.manifold = manifold
        super().__init__(
            law=feng_fotsm_law,
            params=params,
            initial_state=STATE.pack(**dict.fromkeys(MEMORY.fields, 0.0), u_n=real_number("initial_un", initial_un)),
            log_names=("s", "u_n"),
            f=f,
            b=b,
            Ts=period,
            n_states=manifold.order,
            config=dict(
                manifold=manifold,
                f=f,
                b=b,
                T=T,
                k_d=k_d,
                k_T=k_T,
                eta=eta,
                Ts=Ts,
                derivative=derivative,
                initial_un=initial_un,
            ),
            layout=PARAMS,
        )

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

import numpy as np

from fotsm.kernels.status import Status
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
    MEMORY_SIZE,
    BackwardDifference,
    DerivativeEstimator,
    FilteredDifference,
    estimate_derivative,
)
from fotsm.errors import ConfigurationError
from fotsm.kernels.functions import ScalarLike
from fotsm.kernels.jit import kernel
from fotsm.manifold.kernels import manifold_terms
from fotsm.manifold.surface import FOTSMManifold

P_ORDER, P_TS, P_GAIN, P_FILTER, P_FILTER_GAIN, P_DERIV_MODE, P_DERIV_COEF, P_DERIV_INITIAL = range(8)
HEADER = 8
S_FILTER = MEMORY_SIZE


@kernel
def feng_fotsm_law(t, z, params, state, work, u, log):  # type: ignore[no-untyped-def]
    """One sample of Feng, Han and Yu's law; z = [x_1..x_n, f(t, x), b(t, x)]."""
    n = int(params[P_ORDER])
    status = model_input_status(z, n)
    if status != Status.OK:
        return status
    x = z[:n]
    xn_dot = estimate_derivative(
        x[n - 1], state[:MEMORY_SIZE], params[P_TS], params[P_DERIV_MODE], params[P_DERIV_COEF], params[P_DERIV_INITIAL]
    )
    terms = manifold_terms(x, params[HEADER : HEADER + n], params[HEADER + n : HEADER + 2 * n])
    s = xn_dot + terms  # Eq. (2)
    v = -params[P_GAIN] * np.sign(s)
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
        if not isinstance(derivative, BackwardDifference | FilteredDifference):
            raise ConfigurationError(f"derivative must be BackwardDifference or FilteredDifference; got {derivative!r}")
        period = positive("Ts", Ts)
        pole = non_negative("T", T)
        self.switching_gain = non_negative("k_d", k_d) + non_negative("k_T", k_T) + positive("eta", eta)
        decay = math.exp(-pole * period)
        header = np.zeros(HEADER)
        header[P_ORDER] = manifold.order
        header[P_TS] = period
        header[P_GAIN] = self.switching_gain
        header[P_FILTER] = decay
        header[P_FILTER_GAIN] = -math.expm1(-pole * period) / pole if pole > 0 else period
        header[P_DERIV_MODE], header[P_DERIV_COEF], header[P_DERIV_INITIAL] = derivative.packed(period)
        self.manifold = manifold
        super().__init__(
            law=feng_fotsm_law,
            params=np.concatenate([header, manifold.beta, manifold.alphas]),
            initial_state=np.concatenate([np.zeros(MEMORY_SIZE), [real_number("initial_un", initial_un)]]),
            log_names=("s", "u_n"),
            f=f,
            b=b,
            Ts=period,
            n_states=manifold.order,
            config=dict(
                manifold=manifold, f=f, b=b, T=T, k_d=k_d, k_T=k_T, eta=eta, Ts=Ts,
                derivative=derivative, initial_un=initial_un,
            ),
        )

"""The conventional linear sliding mode controller, with sgn switching or a boundary layer.

On the relative-degree-one surface $s = x_n + \\sum_{i<n} c_i x_i$ (Utkin 1977; Slotine and Li,
*Applied Nonlinear Control*, 1991, Ch. 7), with the exponential reaching law
$\\dot s = -q s - K\\operatorname{sw}(s)$ of Gao and Hung (IEEE TIE 40, 1993):

$$u = b^{-1}\\Big(-f - \\sum_{i<n} c_i x_{i+1} - q s - K \\operatorname{sw}(s)\\Big),$$

so that $\\dot s = d - q s - K\\operatorname{sw}(s)$: with $K > \\sup|d|$, s reaches 0 in finite
time and x then decays exponentially with the poles of $p^{n-1} + c_{n-1}p^{n-2} + \\dots + c_1$
(asymptotically, not in finite time). $\\operatorname{sw} = \\operatorname{sgn}$ switches u at
every sample in sliding mode (chattering); the boundary layer $\\operatorname{sw}(s) =
\\operatorname{sat}(s/\\phi)$ (Slotine and Sastry 1983) makes u continuous but keeps s only within
about $\\phi \\sup|d| / K$ of 0. With q equal to the remaining pole, the linearised closed loop
has the poles of a full-order manifold's $\\beta$. The law has no state: each sample uses its own
measurement.

With `discretization="implicit"` the reaching law is discretised by backward Euler on the
prediction $s_{k+1} = s_k + T_s v_k$ of the cancelled model (d unknown, so left out):
$(1 + qT_s)s_{k+1} = s_k - T_s K\\zeta$, $\\zeta \\in \\operatorname{Sgn}(s_{k+1})$, whose one solution
is $\\zeta = \\operatorname{proj}_{[-1,1]}(s_k / (T_s K))$ and
$v_k = -(q s_k + K\\zeta) / (1 + q T_s)$ (Acary and Brogliato 2010; docs/digital-sliding-mode.md).
Outside $|s_k| \\le T_s K$ it is the explicit law (up to the factor $1/(1 + qT_s)$); inside, u
is the equivalent control that puts the predicted s at 0, with no switching.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fotsm._validation import non_negative, positive
from fotsm.controllers.baselines.known_model import (
    DISTURBANCE_BOUND,
    MODEL,
    LinearSurfaceController,
    implicit_period,
    read_linear_surface,
    set_cancelling_control,
)
from fotsm.controllers.discretization import is_implicit
from fotsm.errors import ConfigurationError
from fotsm.kernels.functions import ScalarLike
from fotsm.kernels.jit import kernel
from fotsm.kernels.layout import Block, Layout
from fotsm.kernels.status import OK
from fotsm.kernels.switching import implicit_sgn, switching

#: The law's parameters: K, q, the boundary layer's width phi (0: sgn), then c (then, implicit
#: only, `known_model.IMPLICIT_TAIL`).
PARAMS = Layout("K", "q", "boundary_layer", blocks=(Block("c"),))
P_GAIN, P_REACHING, P_LAYER = PARAMS.offsets("K", "q", "boundary_layer")
HEADER = PARAMS.size


@kernel
def implicit_reaching(s, gain, reaching, period):  # type: ignore[no-untyped-def]
    """v of $\\dot s = -q s - K\\operatorname{Sgn}(s)$ by backward Euler over T_s = period:
    $v = -(q s + K\\zeta)/(1 + qT_s)$, $\\zeta = \\operatorname{proj}_{[-1,1]}(s / (T_s K))$."""
    zeta = implicit_sgn(s, period * gain)
    return -(reaching * s + gain * zeta) / (1.0 + reaching * period)


@kernel
def linear_smc_law(t, z, params, state, work, u, log):  # type: ignore[no-untyped-def]
    """One sample of the conventional law; z = [x_1..x_n, f(t, x), b(t, x)]."""
    status, s, drift = read_linear_surface(z, params[HEADER:])
    if status != OK:
        return status
    log[0] = s
    period = implicit_period(z, params, HEADER)
    if period > 0.0:
        v = implicit_reaching(s, params[P_GAIN], params[P_REACHING], period)
    else:
        v = -params[P_REACHING] * s - params[P_GAIN] * switching(s, params[P_LAYER])
    return set_cancelling_control(u, z, drift, v)


class LinearSlidingModeController(LinearSurfaceController):
    """The conventional sliding mode controller at sample period Ts.

    Parameters: the surface gains `c` = [c_1, ..., c_{n-1}] (empty for n = 1), the switching
    gain `K` > 0 (> sup|d| for sliding), the reaching gain `q` >= 0, the `boundary_layer`
    width phi > 0 (None: sgn switching), the model `f` and `b`, and the `discretization` of the
    sign ("explicit" or "implicit", without a boundary layer).
    """

    needs = (MODEL, DISTURBANCE_BOUND)
    law_name = "the linear sliding mode law"

    def __init__(
        self,
        c: Sequence[float] | np.ndarray,
        *,
        K: float,
        q: float = 0.0,
        boundary_layer: float | None = None,
        f: ScalarLike,
        b: ScalarLike = 1.0,
        Ts: float,
        discretization: str = "explicit",
    ) -> None:
        self.boundary_layer = None if boundary_layer is None else positive("boundary_layer", boundary_layer)
        implicit = is_implicit(discretization)
        if implicit and self.boundary_layer is not None:
            raise ConfigurationError(
                "discretization = 'implicit' replaces the boundary layer (both remove the sign's switching, the "
                "implicit one with a layer T_s K that shrinks with T_s): give one of them, not both"
            )
        super().__init__(
            c,
            layout=PARAMS,
            header=dict(K=positive("K", K), q=non_negative("q", q), boundary_layer=self.boundary_layer or 0.0),
            law=linear_smc_law,
            initial_state=np.zeros(0),
            log_names=("s",),
            f=f,
            b=b,
            Ts=Ts,
            config=dict(c=c, K=K, q=q, boundary_layer=boundary_layer, f=f, b=b, Ts=Ts, discretization=discretization),
            implicit=implicit,
        )

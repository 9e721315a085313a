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
from dataclasses import dataclass

import numpy as np

from fotsm._validation import non_negative, positive
from fotsm.controllers.base import LawParts
from fotsm.controllers.baselines.known_model import (
    DISTURBANCE_BOUND,
    MODEL,
    KnownModelController,
    KnownModelDesign,
    implicit_period,
    read_linear_surface,
    set_cancelling_control,
)
from fotsm.controllers.discretization import is_implicit
from fotsm.controllers.fields import discretization, model_function, number, optional, sample_period, surface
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


@dataclass(frozen=True)
class LinearSMCDesign(KnownModelDesign):
    """The design of the conventional sliding mode law (Utkin 1977; Gao and Hung 1993)."""

    c: Sequence[float] | np.ndarray = surface()
    K: float = number("the switching gain K > 0 (> sup|d| for sliding)")
    q: float = number("the reaching gain q >= 0 of Gao and Hung's q s term", non_negative, default=0.0, unit="1/s")
    boundary_layer: float | None = number(
        "the boundary layer's width phi > 0 of sat(s / phi) (None: sgn)", optional(positive), default=None
    )
    f: ScalarLike = model_function("f", "the model's f(t, x), cancelled")
    b: ScalarLike = model_function("b", "the model's input gain b(t, x), inverted", default=1.0)
    Ts: float = sample_period()
    discretization: str = discretization()


class LinearSlidingModeController(KnownModelController[LinearSMCDesign]):
    """The conventional sliding mode controller at sample period Ts; its parameters are the
    fields of `LinearSMCDesign`: the surface gains `c` = [c_1, ..., c_{n-1}] (empty for n = 1),
    the switching gain `K`, the reaching gain `q`, the `boundary_layer` width phi (None: sgn
    switching), the model `f` and `b`, and the `discretization` of the sign ("explicit" or
    "implicit", without a boundary layer).
    """

    design_type = LinearSMCDesign
    needs = (MODEL, DISTURBANCE_BOUND)
    law_name = "the linear sliding mode law"
    boundary_layer: float | None

    def _assemble(self, design: LinearSMCDesign) -> tuple[LawParts, int]:
        self.boundary_layer = None if design.boundary_layer is None else float(design.boundary_layer)
        implicit = is_implicit(design.discretization)
        if implicit and self.boundary_layer is not None:
            raise ConfigurationError(
                "discretization = 'implicit' replaces the boundary layer (both remove the sign's switching, the "
                "implicit one with a layer T_s K that shrinks with T_s): give one of them, not both"
            )
        header = {"K": design.K, "q": design.q, "boundary_layer": self.boundary_layer or 0.0}
        return self._surface_parts(
            design,
            law=linear_smc_law,
            layout=PARAMS,
            header=header,
            implicit=implicit,
            initial_state=np.zeros(0),
            log_names=("s",),
        )

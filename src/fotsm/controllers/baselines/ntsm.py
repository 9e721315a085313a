"""The nonsingular terminal sliding mode controller of Feng, Yu and Man, "Non-singular terminal
sliding mode control of rigid manipulators", Automatica 38 (2002) 2159-2167, for the
second-order plant $\\dot x_1 = x_2$, $\\dot x_2 = f + d + b u$ with $|d| \\le l_g$:

$$s = x_1 + \\frac{1}{\\beta}\\operatorname{sig}^{p/q}(x_2),\\qquad
u = -b^{-1}\\Big(f + \\beta\\frac{q}{p}\\operatorname{sig}^{2 - p/q}(x_2) + K\\operatorname{sgn}(s)\\Big),
\\qquad K = l_g + \\eta,$$

with $\\beta > 0$ and $1 < p/q < 2$. Then $\\dot s = \\frac{p}{\\beta q}|x_2|^{p/q - 1}(d - K
\\operatorname{sgn}(s))$: s reaches 0 in finite time, and on s = 0,
$\\dot x_1 = -\\operatorname{sig}^{q/p}(\\beta x_1)$ reaches 0 in finite time. The exponent
$2 - p/q$ is positive, so u stays bounded where the earlier TSM $s = x_2 + \\beta\\operatorname{sig}^{q/p}(x_1)$
needs $|x_1|^{q/p - 1}$ (the singularity this law removes). The paper asks p and q odd so that
$x_2^{p/q}$ is real; the sign-preserving power $\\operatorname{sig}$ that it means allows any
positive integers. u switches with sgn: it chatters. No state: each sample uses its own
measurement.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from fotsm._validation import positive_int
from fotsm.controllers.base import LawParts
from fotsm.controllers.baselines.known_model import (
    DISTURBANCE_BOUND,
    MODEL,
    KnownModelController,
    KnownModelDesign,
    model_input_status,
    set_control,
)
from fotsm.controllers.design import AsGiven, Context, declared
from fotsm.controllers.fields import model_function, number, sample_period
from fotsm.errors import ConfigurationError
from fotsm.kernels.functions import ScalarLike
from fotsm.kernels.jit import kernel
from fotsm.kernels.layout import Layout
from fotsm.kernels.power import sig_power
from fotsm.kernels.status import OK
from fotsm.kernels.switching import sgn

#: The law's parameters: beta, p/q, K.
PARAMS = Layout("beta", "ratio", "K")
P_BETA, P_RATIO, P_GAIN = PARAMS.offsets("beta", "ratio", "K")


@kernel
def ntsm_law(t, z, params, state, work, u, log):  # type: ignore[no-untyped-def]
    """One sample of the NTSM law; z = [x_1, x_2, f(t, x), b(t, x)]."""
    status = model_input_status(z, 2)
    if status != OK:
        return status
    beta, ratio = params[P_BETA], params[P_RATIO]
    s = z[0] + sig_power(z[1], ratio) / beta
    log[0] = s
    return set_control(u, -(z[2] + beta / ratio * sig_power(z[1], 2.0 - ratio) + params[P_GAIN] * sgn(s)) / z[3])


def _exponent_integer(description: str) -> Any:
    return declared(description, check=positive_int, form=AsGiven(int))


@dataclass(frozen=True)
class NTSMDesign(KnownModelDesign):
    """The design of Feng, Yu and Man's NTSM law, s = x_1 + sig^(p/q)(x_2) / beta, for second-order plants."""

    beta: float = number("beta > 0 of the surface s = x_1 + sig^(p/q)(x_2) / beta", positional=True)
    p: int = _exponent_integer("the numerator p of the exponent p/q in (1, 2)")
    q: int = _exponent_integer("the denominator q of the exponent p/q in (1, 2)")
    K: float = number("the switching gain K = l_g + eta > sup|d|")
    f: ScalarLike = model_function("f", "the model's f(t, x), cancelled")
    b: ScalarLike = model_function("b", "the model's input gain b(t, x), inverted", default=1.0)
    Ts: float = sample_period()

    def _check_together(self) -> None:
        if not 1 < Fraction(self.p, self.q) < 2:
            raise ConfigurationError(
                f"p/q must lie in (1, 2) for a nonsingular terminal sliding mode; got p/q = {self.p}/{self.q}"
            )

    @classmethod
    def context(cls, plant: Any) -> Context:
        if plant.n_states != 2:
            raise ConfigurationError(
                f"controller 'ntsm' (Feng, Yu and Man 2002) is for second-order plants; the plant has {plant.n_states} states"
            )
        return super().context(plant)


class NonsingularTSMController(KnownModelController[NTSMDesign]):
    """Feng, Yu and Man's NTSM controller for second-order plants, at sample period Ts; its
    parameters are the fields of `NTSMDesign`: `beta`, the integers `p` > `q` > 0 with
    p/q < 2, the switching gain `K`, and the model `f` and `b`.
    """

    design_type = NTSMDesign
    needs = (MODEL, DISTURBANCE_BOUND)
    law_name = "the nonsingular terminal sliding mode law"
    ratio: Fraction

    def _assemble(self, design: NTSMDesign) -> tuple[LawParts, int]:
        self.ratio = Fraction(design.p, design.q)
        return self._model_parts(
            design,
            law=ntsm_law,
            layout=PARAMS,
            params=PARAMS.pack(beta=design.beta, ratio=float(self.ratio), K=design.K),
            initial_state=np.zeros(0),
            log_names=("s",),
            n_states=2,
        )

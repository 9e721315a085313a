"""The continuous twisting algorithm of Torres-Gonzalez, Fridman and Moreno, "Continuous
twisting algorithm", 54th IEEE Conference on Decision and Control (2015) 5397-5401: a
continuous control that brings an output of relative degree two and its derivative to zero
in finite time against a Lipschitz disturbance (a third-order sliding mode).

For the double integrator $\\ddot\\sigma = v + \\rho(t)$ with $|\\dot\\rho| \\le L$:

$$v = -k_1 \\operatorname{sig}^{1/3}(\\sigma) - k_2 \\operatorname{sig}^{1/2}(\\dot\\sigma) + \\eta,\\qquad
\\dot\\eta = -k_3 \\operatorname{sgn}(\\sigma) - k_4 \\operatorname{sgn}(\\dot\\sigma),$$

so that $\\sigma = \\dot\\sigma = 0$ after a finite time and $\\eta \\to -\\rho$: the integral
term takes over the disturbance, as super-twisting's does for relative degree one, and v is
continuous (only $\\dot\\eta$ switches). A usual gain set is
$k_1 = 7 L^{2/3}$, $k_2 = 5 L^{1/2}$, $k_3 = 2.3 L$, $k_4 = 1.1 L$
(`continuous_twisting_gains`). Doubt: the law is restated from the literature that cites it
and from an implementation that uses this gain set; the 2015 text and its conditions on the
gains were not at hand, so no condition beyond k_i > 0 is checked.

On the chain of Eq. (1), x_n' = f + d + b u, with the model f, b known, the output is
$\\sigma = x_{n-1} + \\sum_{i \\le n-2} c_i x_i$ (x_1 for n = 2; c Hurwitz, as the conventional
surfaces of `linear_smc`, one relative degree further from u), and

$$u = b^{-1}\\Big(-f - \\sum_{i \\le n-2} c_i x_{i+2} + v\\Big),\\qquad
\\dot\\sigma = x_n + \\sum_{i \\le n-2} c_i x_{i+1},$$

so that $\\ddot\\sigma = d + v$: with $|\\dot d| \\le L$, sigma and its derivative reach 0 in
finite time, and then x decays exponentially with the poles of c (in finite time for n = 2,
where sigma is x_1 itself). The extension to n > 2 through the surface is fotsm's own.

Discretisation, as super-twisting's: at each sample form sigma and its derivative, step eta
by Euler with the sample's own signs, then output u; each sample uses its own measurement.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from fotsm._validation import positive, real_number
from fotsm.controllers.base import LawParts
from fotsm.controllers.baselines.known_model import (
    DISTURBANCE_RATE_BOUND,
    MODEL,
    KnownModelController,
    KnownModelDesign,
    model_input_status,
    set_cancelling_control,
)
from fotsm.controllers.design import Context
from fotsm.controllers.fields import model_function, number, sample_period, surface
from fotsm.errors import ConfigurationError
from fotsm.kernels.functions import ScalarLike
from fotsm.kernels.jit import kernel
from fotsm.kernels.layout import Block, Layout
from fotsm.kernels.power import sig_power
from fotsm.kernels.status import OK
from fotsm.kernels.switching import sgn

#: The law's parameters: Ts, k1..k4, then c (n - 2 gains).
PARAMS = Layout("Ts", "k1", "k2", "k3", "k4", blocks=(Block("c"),))
P_TS, P_K1, P_K2, P_K3, P_K4 = PARAMS.offsets("Ts", "k1", "k2", "k3", "k4")
HEADER = PARAMS.size
#: The law's state: eta, the integral of -k3 sgn(sigma) - k4 sgn(sigma').
STATE = Layout("eta")
S_ETA = STATE.offset("eta")


@kernel
def relative_degree_two_output(x, c):  # type: ignore[no-untyped-def]
    """$(\\sigma, \\dot\\sigma, \\text{drift})$ of $\\sigma = x_{n-1} + \\sum_{i \\le n-2} c_i x_i$:
    its derivative $x_n + \\sum c_i x_{i+1}$ and the state's part of $\\ddot\\sigma$, $\\sum c_i x_{i+2}$."""
    n = x.size
    sigma = x[n - 2]
    rate = x[n - 1]
    drift = 0.0
    for i in range(n - 2):
        sigma += c[i] * x[i]
        rate += c[i] * x[i + 1]
        drift += c[i] * x[i + 2]
    return sigma, rate, drift


@kernel
def continuous_twisting_law(t, z, params, state, work, u, log):  # type: ignore[no-untyped-def]
    """One sample of the continuous twisting law; z = [x_1..x_n, f(t, x), b(t, x)]; state = [eta]."""
    n = z.size - 2
    status = model_input_status(z, n)
    if status != OK:
        return status
    sigma, rate, drift = relative_degree_two_output(z[:n], params[HEADER:])
    state[S_ETA] -= params[P_TS] * (params[P_K3] * sgn(sigma) + params[P_K4] * sgn(rate))
    v = -params[P_K1] * sig_power(sigma, 1.0 / 3.0) - params[P_K2] * sig_power(rate, 0.5) + state[S_ETA]
    log[0] = sigma
    log[1] = state[S_ETA]
    return set_cancelling_control(u, z, drift, v)


def continuous_twisting_gains(rate_bound: float) -> tuple[float, float, float, float]:
    """$(k_1, k_2, k_3, k_4) = (7 L^{2/3}, 5 L^{1/2}, 2.3 L, 1.1 L)$ for $|\\dot d| \\le L$."""
    bound = positive("rate_bound", rate_bound)
    return 7.0 * bound ** (2.0 / 3.0), 5.0 * math.sqrt(bound), 2.3 * bound, 1.1 * bound


@dataclass(frozen=True)
class ContinuousTwistingDesign(KnownModelDesign):
    """The design of the continuous twisting law on sigma = x_(n-1) + c^T x, model known."""

    c: Sequence[float] | np.ndarray = surface(relative_degree=2)
    k1: float = number("k1 > 0, the gain of -k1 sig^(1/3)(sigma) (7 L^(2/3) for |d'| <= L)")
    k2: float = number("k2 > 0, the gain of -k2 sig^(1/2)(sigma') (5 L^(1/2))")
    k3: float = number("k3 > 0, the gain of eta' = -k3 sgn(sigma) - ... (2.3 L)")
    k4: float = number("k4 > 0, the gain of eta' = ... - k4 sgn(sigma') (1.1 L)")
    f: ScalarLike = model_function("f", "the model's f(t, x), cancelled")
    b: ScalarLike = model_function("b", "the model's input gain b(t, x), inverted", default=1.0)
    Ts: float = sample_period()
    initial_eta: float = number("eta(0), the integral term's initial value", real_number, default=0.0)

    @classmethod
    def context(cls, plant: Any) -> Context:
        if plant.n_states < 2:
            raise ConfigurationError(
                "the continuous twisting algorithm needs a plant of order >= 2 (its output sigma has relative degree 2); "
                f"the plant has {plant.n_states} state"
            )
        return super().context(plant)


class ContinuousTwistingController(KnownModelController[ContinuousTwistingDesign]):
    """The continuous twisting controller at sample period Ts; its parameters are the fields of
    `ContinuousTwistingDesign`: the output's gains `c` = [c_1, ..., c_{n-2}] (empty for n = 2),
    the gains `k1`..`k4`, the model `f` and `b`, and `initial_eta` (eta(0)).
    """

    design_type = ContinuousTwistingDesign
    needs = (MODEL, DISTURBANCE_RATE_BOUND)
    law_name = "the continuous twisting law"

    def _assemble(self, design: ContinuousTwistingDesign) -> tuple[LawParts, int]:
        header = {"Ts": design.Ts, "k1": design.k1, "k2": design.k2, "k3": design.k3, "k4": design.k4}
        initial = STATE.pack(eta=design.initial_eta)
        return self._surface_parts(
            design,
            law=continuous_twisting_law,
            layout=PARAMS,
            header=header,
            relative_degree=2,
            initial_state=initial,
            log_names=("s", "eta"),
            state_names=STATE.fields,
        )

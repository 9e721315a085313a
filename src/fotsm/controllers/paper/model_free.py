"""The model-free adaptive FOTSM controller, Eqs. (23), (28), (29): only the state is measured.

$$\\dot u + \\chi u = \\chi\\tau,\\qquad
\\tau = -(k + \\eta)\\operatorname{sgn}(s) - \\hat W^T\\varphi(y)/\\chi,\\qquad
\\dot{\\hat W} = s\\,\\varphi(y)/\\gamma_2.$$

The network estimates the lumped unknown $\\rho_2$ of Eq. (26); the low-pass filter smooths u
(Remark 5). Discretisation at sample period Ts, at each sample $t_k$: estimate $\\dot x_n$,
form s and phi, step W by Euler (Eq. 29), form tau with the new W (Eq. 28), and advance the
filter exactly over one sample with tau held, $u_k = a u_{k-1} + (1 - a)\\tau_k$,
$a = e^{-\\chi T_s}$ (Eq. 23): stable for any Ts.
"""

from __future__ import annotations

from dataclasses import dataclass

from fotsm._validation import real_number
from fotsm.controllers.anti_windup import AntiWindup
from fotsm.controllers.derivative import DerivativeEstimator
from fotsm.controllers.fields import anti_windup, derivative, initial_weights, manifold, network, number, sample_period
from fotsm.controllers.paper.adaptive import (
    P_CHI,
    P_FILTER,
    P_GAIN,
    S_INTEGRAL,
    AdaptiveFOTSMController,
    PaperLawDesign,
    adaptive_fotsm_update,
    all_finite,
    anti_windup_on,
    finish_sample,
    limited_output,
)
from fotsm.kernels.jit import kernel
from fotsm.kernels.status import NONFINITE_INPUT
from fotsm.kernels.switching import sgn
from fotsm.manifold.surface import FOTSMManifold
from fotsm.networks.rbf import RBFNetwork


@kernel
def model_free_law(t, z, params, state, work, u, log):  # type: ignore[no-untyped-def]
    """One sample of Eqs. (23), (28), (29); z is the measured state."""
    if not all_finite(z):
        return NONFINITE_INPUT
    s, _terms, output = adaptive_fotsm_update(z, params, state, work)
    tau = -params[P_GAIN] * sgn(s) - output / params[P_CHI]  # Eq. (28)
    a = params[P_FILTER]
    previous = state[S_INTEGRAL]
    state[S_INTEGRAL] = a * previous + (1.0 - a) * tau  # Eq. (23)
    if anti_windup_on(params):
        limited_output(previous, 0.0, 1.0, params, state, u)  # Eq. (23), limited
    else:
        u[0] = state[S_INTEGRAL]
    return finish_sample(s, output, params, state, u, log)


@dataclass(frozen=True)
class ModelFreeDesign(PaperLawDesign):
    """The design of the model-free law of Section 4 (Eqs. 23, 28, 29): it needs neither f nor b."""

    manifold: FOTSMManifold = manifold()
    network: RBFNetwork | None = network()
    k_eta: float = number("k + eta > 0, the switching gain of Eq. (28); Theorem 4 asks k > (|W~^T phi| + eps_N)/chi")
    gamma: float = number("gamma_2 > 0 of the adaptive law, Eq. (29): W moves at the rate 1/gamma_2")
    chi: float = number("chi > 0, the pole of the low-pass filter of Eq. (23)", unit="1/s")
    Ts: float = sample_period()
    derivative: DerivativeEstimator = derivative()
    initial_u: float = number("u(0), the filter's initial output (Eq. 23)", real_number, default=0.0)
    initial_weights: object = initial_weights()
    anti_windup: AntiWindup | None = anti_windup(
        "the actuator's limits, with the filter state u of Eq. (23) kept from winding up against them"
    )


class ModelFreeController(AdaptiveFOTSMController[ModelFreeDesign]):
    """The model-free controller of Section 4 (Eqs. 23, 28, 29), at sample period Ts; its
    parameters are the fields of `ModelFreeDesign`: the `manifold` (Eq. 2), the `network`
    (Eq. 5), the gains `k_eta`, `gamma` and `chi`, the `derivative` estimator of x_n'
    (`BackwardDifference`, `FilteredDifference` or `LevantDifferentiator`), `initial_u`,
    `initial_weights` and `anti_windup` (an `AntiWindup`: the output is then limited). It needs
    neither f nor b.
    """

    design_type = ModelFreeDesign
    needs = ()
    law = staticmethod(model_free_law)
    integral = ("initial_u", "u_filter")

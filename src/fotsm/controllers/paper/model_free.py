"""The model-free adaptive FOTSM controller, Eqs. (23), (28), (29): only the state is measured.

$$\\dot u + \\chi u = \\chi\\tau,\\qquad
\\tau = -(k + \\eta)\\operatorname{sgn}(s) - \\hat W^T\\varphi(y)/\\chi,\\qquad
\\dot{\\hat W} = s\\,\\varphi(y)/\\gamma_2.$$

The network estimates the lumped unknown $\\rho_2$ of Eq. (26); the low-pass filter smooths u
(Remark 5). Discretisation at sample period Ts, at each sample $t_k$: estimate $\\dot x_n$,
form s and phi, step W by Euler (Eq. 29), form tau with the new W (Eq. 28), and advance the
filter exactly over one sample with tau held, $u_k = a u_{k-1} + (1 - a)\\tau_k$,
$a = e^{-\\chi T_s}$ (Eq. 23): stable for any Ts.

With `discretization="implicit"` the sign of Eq. (28) is taken of the predicted next s. Over
one sample with tau held, the filter moves u by $(1 - a)(\\tau_k - u_{k-1})$ and s follows
$b\\,\\Delta u$; the network's estimate of $\\rho_2$ (Eq. 25, which holds the $-\\chi u$ part)
cancels its own term, so $s_{k+1} = s_k - \\hat b(1 - a)(k + \\eta)\\zeta$ and
$\\zeta = \\operatorname{proj}_{[-1,1]}(s_k / (\\hat b(1 - a)(k + \\eta)))$. This needs what the
paper's law does not: a nominal input gain $\\hat b$ (`nominal_b`). In the layer the sampled
loop is $s_{k+1} = (1 - b/\\hat b)s_k$: it never overshoots for $\\hat b \\ge b$ (an upper bound
on b, $1/c_1$ of Assumption 2, is the safe choice) and diverges to the explicit switching for
$\\hat b < b/2$ (docs/digital-sliding-mode.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fotsm._validation import positive, real_number
from fotsm.controllers.anti_windup import AntiWindup
from fotsm.controllers.derivative import DerivativeEstimator
from fotsm.controllers.discretization import is_implicit
from fotsm.controllers.fields import (
    anti_windup,
    derivative,
    discretization,
    initial_weights,
    manifold,
    network,
    nominal_b,
    number,
    sample_period,
)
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
    switching_term,
)
from fotsm.errors import ConfigurationError
from fotsm.kernels.jit import kernel
from fotsm.kernels.status import NONFINITE_INPUT
from fotsm.manifold.surface import FOTSMManifold
from fotsm.networks.rbf import RBFNetwork


@kernel
def model_free_law(t, z, params, state, work, u, log):  # type: ignore[no-untyped-def]
    """One sample of Eqs. (23), (28), (29); z is the measured state."""
    if not all_finite(z):
        return NONFINITE_INPUT
    s, _terms, output = adaptive_fotsm_update(z, params, state, work)
    tau = -params[P_GAIN] * switching_term(s, params, state) - output / params[P_CHI]  # Eq. (28)
    a = params[P_FILTER]
    previous = state[S_INTEGRAL]
    state[S_INTEGRAL] = a * previous + (1.0 - a) * tau  # Eq. (23)
    if anti_windup_on(params):
        limited_output(previous, 0.0, 1.0, params, state, u)  # Eq. (23), limited
    else:
        u[0] = state[S_INTEGRAL]
    return finish_sample(s, output, params, state, u, log)


def model_free_switching_step(discretization: str, nominal_b: float | None, *, chi: float, Ts: float, k_eta: float) -> float:
    """h = b^(1 - e^{-chi Ts})(k + eta) of the implicit sign (0.0 explicit); `nominal_b` is
    required for "implicit" and refused for "explicit"."""
    if not is_implicit(discretization):
        if nominal_b is not None:
            raise ConfigurationError(
                "nominal_b is used only by discretization = 'implicit' (the explicit law needs no model); "
                f"got nominal_b = {nominal_b!r}"
            )
        return 0.0
    if nominal_b is None:
        raise ConfigurationError(
            "discretization = 'implicit' of the model-free law needs nominal_b, a nominal input gain b > 0 (an "
            "upper bound on b never overshoots): s moves by b (1 - e^(-chi Ts)) (k + eta) zeta over one sample"
        )
    return positive("nominal_b", nominal_b) * -np.expm1(-positive("chi", chi) * positive("Ts", Ts)) * positive("k_eta", k_eta)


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
    discretization: str = discretization()
    nominal_b: float | None = nominal_b()


class ModelFreeController(AdaptiveFOTSMController[ModelFreeDesign]):
    """The model-free controller of Section 4 (Eqs. 23, 28, 29), at sample period Ts; its
    parameters are the fields of `ModelFreeDesign`: the `manifold` (Eq. 2), the `network`
    (Eq. 5), the gains `k_eta`, `gamma` and `chi`, the `derivative` estimator of x_n'
    (`BackwardDifference`, `FilteredDifference` or `LevantDifferentiator`), `initial_u`,
    `initial_weights`, `anti_windup` (an `AntiWindup`: the output is then limited), and the
    `discretization` of the sign of Eq. (28) (implicit needs `nominal_b`, a nominal input gain
    b > 0). It needs neither f nor b (explicit).
    """

    design_type = ModelFreeDesign
    needs = ()
    law = staticmethod(model_free_law)
    integral = ("initial_u", "u_filter")

    def _switching_step(self, design: ModelFreeDesign) -> float:
        return model_free_switching_step(
            design.discretization, design.nominal_b, chi=design.chi, Ts=design.Ts, k_eta=design.k_eta
        )

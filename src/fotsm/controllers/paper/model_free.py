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

from typing import Any

import numpy as np

from fotsm._validation import positive, real_number
from fotsm.controllers.anti_windup import AntiWindup
from fotsm.controllers.derivative import BackwardDifference, DerivativeEstimator
from fotsm.controllers.discretization import is_implicit
from fotsm.controllers.paper.adaptive import (
    P_CHI,
    P_FILTER,
    P_GAIN,
    S_INTEGRAL,
    AdaptiveFOTSMController,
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
    tau = -params[P_GAIN] * switching_term(s, params) - output / params[P_CHI]  # Eq. (28)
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


class ModelFreeController(AdaptiveFOTSMController):
    """The model-free controller of Section 4 (Eqs. 23, 28, 29), at sample period Ts.

    Parameters: the `manifold` (Eq. 2), the `network` (Eq. 5; `RBFNetwork.evenly_spaced(n + 1)`
    by default), `k_eta` = k + eta > 0 (Theorem 4 asks k > (|W~^T phi| + eps_N)/chi),
    `gamma` = gamma2 > 0, the filter pole `chi` > 0, the `derivative` estimator of x_n'
    (`BackwardDifference`, `FilteredDifference` or `LevantDifferentiator`), `initial_u` (u(0)),
    `initial_weights` (W(0), zeros by default), and `anti_windup` (an `AntiWindup`: the
    actuator's limits and how the filter state u of Eq. 23 is kept from winding up against
    them; the output is then limited to them), and the `discretization` of the sign of Eq. (28)
    ("explicit" or "implicit"; implicit needs `nominal_b`, a nominal input gain b > 0). It
    needs neither f nor b (explicit).
    """

    needs = ()

    def __init__(
        self,
        manifold: FOTSMManifold,
        network: RBFNetwork | None = None,
        *,
        k_eta: float,
        gamma: float,
        chi: float,
        Ts: float,
        derivative: DerivativeEstimator = BackwardDifference(),
        initial_u: float = 0.0,
        initial_weights: Any = None,
        anti_windup: AntiWindup | None = None,
        discretization: str = "explicit",
        nominal_b: float | None = None,
    ) -> None:
        self._build(
            model_free_law,
            manifold,
            network,
            Ts=Ts,
            k_eta=k_eta,
            gamma=gamma,
            chi=positive("chi", chi),
            derivative=derivative,
            initial_integral=real_number("initial_u", initial_u),
            initial_weights=initial_weights,
            integral_name="u_filter",
            anti_windup=anti_windup,
            switching_step=model_free_switching_step(discretization, nominal_b, chi=chi, Ts=Ts, k_eta=k_eta),
            config=dict(
                manifold=manifold,
                network=network,
                k_eta=k_eta,
                gamma=gamma,
                chi=chi,
                Ts=Ts,
                derivative=derivative,
                initial_u=initial_u,
                initial_weights=initial_weights,
                anti_windup=anti_windup,
                discretization=discretization,
                nominal_b=nominal_b,
            ),
        )

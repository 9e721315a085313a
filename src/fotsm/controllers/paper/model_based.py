"""The model-based adaptive FOTSM controller, Eqs. (6)-(9): f and b known, d and its bounds not.

$$u = b(x,t)^{-1}(u_1 + u_2),\\qquad
u_1 = -f(x,t) - \\sum_i \\beta_i \\operatorname{sig}^{\\alpha_i}(x_i),$$
$$\\dot u_2 = -\\hat W^T\\varphi(y) - (k + \\eta)\\operatorname{sgn}(s),\\qquad
\\dot{\\hat W} = s\\,\\varphi(y)/\\gamma_1.$$

The network estimates $\\rho_1 = \\dot d$; the integrator makes u continuous (Remark 2).

Discretisation at sample period Ts, at each sample $t_k$ in this order: estimate $\\dot x_n$,
form s (Eq. 2) and phi (Eq. 5), step W by Euler (Eq. 9), then u2 by Euler with the new W
(Eq. 8), and output u (Eq. 6): the control uses the current sample, with no extra delay.

With `discretization="implicit"` the sign of Eq. (8) is taken of the predicted next s. With
u1 cancelling the model, $s = d + u_2$, so $\\dot s = \\rho_1 + \\dot u_2$; the network's own
estimate $\\hat W^T\\varphi$ of $\\rho_1$ cancels the $-\\hat W^T\\varphi$ of Eq. (8), and the
prediction is $s_{k+1} = s_k - T_s(k + \\eta)\\zeta$, $\\zeta \\in \\operatorname{Sgn}(s_{k+1})$:
$\\zeta = \\operatorname{proj}_{[-1,1]}(s_k / (T_s(k + \\eta)))$ (docs/digital-sliding-mode.md).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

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
    model_function,
    network,
    number,
    sample_period,
)
from fotsm.controllers.paper.adaptive import (
    P_GAIN,
    P_ORDER,
    P_TS,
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
from fotsm.kernels.functions import ScalarFunction, ScalarLike, scalar_function
from fotsm.kernels.jit import PREPARE_SIGNATURE, kernel, try_compile
from fotsm.kernels.status import NONFINITE_INPUT, SINGULAR_INPUT_GAIN
from fotsm.manifold.surface import FOTSMManifold
from fotsm.networks.rbf import RBFNetwork


@kernel
def model_based_law(t, z, params, state, work, u, log):  # type: ignore[no-untyped-def]
    """One sample of Eqs. (6)-(9); z = [x_1..x_n, f(t, x), b(t, x)]."""
    if not all_finite(z):
        return NONFINITE_INPUT
    n = int(params[P_ORDER])
    f = z[n]
    b = z[n + 1]
    if b == 0.0:
        return SINGULAR_INPUT_GAIN
    s, terms, output = adaptive_fotsm_update(z, params, state, work)
    previous = state[S_INTEGRAL]
    state[S_INTEGRAL] += params[P_TS] * (-output - params[P_GAIN] * switching_term(s, params, state))  # Eq. (8)
    u1 = -f - terms  # Eq. (7)
    if anti_windup_on(params):
        limited_output(previous, u1 / b, 1.0 / b, params, state, u)  # Eq. (6), limited
    else:
        u[0] = (u1 + state[S_INTEGRAL]) / b  # Eq. (6)
    return finish_sample(s, output, params, state, u, log)


def model_based_switching_step(discretization: str, *, Ts: float, k_eta: float) -> float:
    """h = T_s (k + eta) of the implicit sign of Eq. (8) (0.0 explicit)."""
    return positive("Ts", Ts) * positive("k_eta", k_eta) if is_implicit(discretization) else 0.0


@functools.lru_cache(maxsize=256)
def model_prepare(f: ScalarFunction, b: ScalarFunction) -> Any:
    """`prepare(t, x, params, z)` writing z = [x, f(t, x), b(t, x)], compiled when f, b are."""
    f_call, b_call = f.call, b.call

    def prepare(t: float, x: np.ndarray, params: np.ndarray, z: np.ndarray) -> None:
        n = x.size
        for i in range(n):
            z[i] = x[i]
        z[n] = f_call(t, x)
        z[n + 1] = b_call(t, x)

    if f.compiled and b.compiled:
        return try_compile(prepare, PREPARE_SIGNATURE, "the model-based controller's model", glue=True)
    return prepare


class GivenModel:
    """What every controller given the model f, b shares (a mixin of `SampledController`s): the
    model as `ScalarFunction`s, the `prepare` step writing z = [x, f, b], and the model's values
    named in error messages."""

    n_states: int
    model_f: ScalarFunction
    model_b: ScalarFunction

    def _take_model(self, f: ScalarLike, b: ScalarLike) -> Any:
        """Keep the model f, b (numbers or functions of (t, x)); its compiled `prepare` step."""
        self.model_f = scalar_function("f", f)
        self.model_b = scalar_function("b", b)
        return model_prepare(self.model_f, self.model_b)

    def _describe_knowledge(self, z: np.ndarray) -> str:
        n = self.n_states
        return f", model f(t, x) = {z[n]:g}, b(t, x) = {z[n + 1]:g}"


@dataclass(frozen=True)
class ModelBasedDesign(PaperLawDesign):
    """The design of the model-based law of Section 3 (Eqs. 6-9): f and b known, d and its bounds not."""

    manifold: FOTSMManifold = manifold()
    network: RBFNetwork | None = network()
    f: ScalarLike = model_function("f", "the model's f(t, x) of Eq. (1), cancelled by u_1 of Eq. (7)")
    b: ScalarLike = model_function("b", "the model's input gain b(t, x) of Eq. (1), inverted by Eq. (6)", default=1.0)
    k_eta: float = number(
        "k + eta > 0, the switching gain of Eq. (8) (the tables give only the sum); Theorem 2 asks k > |W~^T phi| + eps_N"
    )
    gamma: float = number("gamma_1 > 0 of the adaptive law, Eq. (9): W moves at the rate 1/gamma_1")
    Ts: float = sample_period()
    derivative: DerivativeEstimator = derivative()
    initial_u2: float = number("u_2(0), the integrator's initial value (Eq. 8)", real_number, default=0.0)
    initial_weights: object = initial_weights()
    anti_windup: AntiWindup | None = anti_windup(
        "the actuator's limits, with the u_2 integrator of Eq. (8) kept from winding up against them"
    )
    discretization: str = discretization()


class ModelBasedController(GivenModel, AdaptiveFOTSMController[ModelBasedDesign]):
    """The model-based controller of Section 3 (Eqs. 6-9), at sample period Ts; its parameters
    are the fields of `ModelBasedDesign`: the `manifold` (Eq. 2), the `network` (Eq. 5), the
    model `f` and `b` (numbers or functions of (t, x); they may differ from the plant's), the
    gains `k_eta` and `gamma`, the `derivative` estimator of x_n', `initial_u2`,
    `initial_weights`, `anti_windup` (an `AntiWindup`: the output is then limited) and the
    `discretization` of the sign of Eq. (8).
    """

    design_type = ModelBasedDesign
    needs = ("model f, b",)
    law = staticmethod(model_based_law)
    integral = ("initial_u2", "u2")

    def _model_input(self, design: ModelBasedDesign) -> tuple[object, int]:
        return self._take_model(design.f, design.b), 2

    def _switching_step(self, design: ModelBasedDesign) -> float:
        return model_based_switching_step(design.discretization, Ts=design.Ts, k_eta=design.k_eta)

"""The super-twisting algorithm of Levant, "Sliding order and sliding accuracy in sliding mode
control", Int. J. Control 58 (1993) 1247-1263, on the surface $s = x_n + \\sum_{i<n} c_i x_i$.

With the model f, b cancelling the known part of $\\dot s$:

$$u = b^{-1}\\Big(-f - \\sum_{i<n} c_i x_{i+1} + v\\Big),\\qquad
v = -k_1 \\operatorname{sig}^{1/2}(s) + w,\\qquad \\dot w = -k_2 \\operatorname{sgn}(s),$$

so that $\\dot s = d + v$: a second-order sliding mode, $s = \\dot s = 0$ in finite time when
$|\\dot d| \\le L$ and the gains are large enough; the usual tuning is $k_1 = 1.5\\sqrt{L}$,
$k_2 = 1.1 L$ (Levant 1998, 2003; `levant_gains`). u is continuous (w integrates the sgn).
The issue asks it for second-order plants; nothing in it depends on n, so it runs on any chain.

Discretisation, as the paper's model-based law: at each sample form s, step w by Euler with
the sample's own sgn(s), then output u. With `discretization="implicit"`, the implicit scheme
of Brogliato, Polyakov and Efimov (IEEE TAC 65, 2020) on the cancelled model's prediction:

$$s_{k+1} = s_k + T_s\\big(-k_1\\operatorname{sig}^{1/2}(s_{k+1}) + w_{k+1}\\big),\\qquad
w_{k+1} = w_k - T_s k_2 \\zeta,\\qquad \\zeta \\in \\operatorname{Sgn}(s_{k+1}),$$

solved in closed form with $p = s_k + T_s w_k$: if $|p| \\le T_s^2 k_2$ then $s_{k+1} = 0$,
$\\zeta = p / (T_s^2 k_2)$; else $\\zeta = \\operatorname{sgn}(p)$ and $\\sqrt{|s_{k+1}|}$ is the
positive root of $r^2 + T_s k_1 r = |p| - T_s^2 k_2$. The output is
$v_k = -k_1\\operatorname{sig}^{1/2}(s_{k+1}) + w_{k+1}$ (docs/digital-sliding-mode.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fotsm._validation import positive, real_number
from fotsm.controllers.base import LawParts
from fotsm.controllers.baselines.known_model import (
    DISTURBANCE_RATE_BOUND,
    MODEL,
    KnownModelController,
    KnownModelDesign,
    implicit_period,
    read_linear_surface,
    set_cancelling_control,
)
from fotsm.controllers.discretization import is_implicit
from fotsm.controllers.fields import discretization, model_function, number, sample_period, surface
from fotsm.kernels.functions import ScalarLike
from fotsm.kernels.jit import kernel
from fotsm.kernels.layout import Block, Layout
from fotsm.kernels.power import sig_power
from fotsm.kernels.status import OK
from fotsm.kernels.switching import sgn

#: The law's parameters: Ts, k1, k2, then c (then, implicit only, `known_model.IMPLICIT_TAIL`).
PARAMS = Layout("Ts", "k1", "k2", blocks=(Block("c"),))
P_TS, P_K1, P_K2 = PARAMS.offsets("Ts", "k1", "k2")
HEADER = PARAMS.size
#: The law's state: w, the integral of -k2 sgn(s).
STATE = Layout("w")
S_W = STATE.offset("w")


@kernel
def implicit_super_twisting(s, w, period, k1, k2):  # type: ignore[no-untyped-def]
    """(s_{k+1}, zeta) of the implicit super-twisting step (Brogliato, Polyakov and Efimov 2020)
    from s_k = s and w_k = w: the one solution of s_{k+1} = p - T_s^2 k_2 zeta - T_s k_1
    sig^{1/2}(s_{k+1}), zeta in Sgn(s_{k+1}), p = s + T_s w."""
    p = s + period * w
    layer = period * period * k2
    if abs(p) <= layer:
        return 0.0, p / layer
    zeta = sgn(p)
    half = 0.5 * period * k1
    root = np.sqrt(half * half + abs(p) - layer) - half
    return zeta * root * root, zeta


@kernel
def super_twisting_law(t, z, params, state, work, u, log):  # type: ignore[no-untyped-def]
    """One sample of the super-twisting law; z = [x_1..x_n, f(t, x), b(t, x)]; state = [w]."""
    status, s, drift = read_linear_surface(z, params[HEADER:])
    if status != OK:
        return status
    log[0] = s
    if implicit_period(z, params, HEADER) > 0.0:
        s_next, zeta = implicit_super_twisting(s, state[S_W], params[P_TS], params[P_K1], params[P_K2])
        state[S_W] -= params[P_TS] * params[P_K2] * zeta
        v = -params[P_K1] * sig_power(s_next, 0.5) + state[S_W]
    else:
        state[S_W] -= params[P_TS] * params[P_K2] * sgn(s)
        v = -params[P_K1] * sig_power(s, 0.5) + state[S_W]
    log[1] = state[S_W]
    return set_cancelling_control(u, z, drift, v)


def levant_gains(rate_bound: float) -> tuple[float, float]:
    """$(k_1, k_2) = (1.5\\sqrt{L}, 1.1 L)$ for $|\\dot d| \\le L$, the usual super-twisting tuning."""
    bound = positive("rate_bound", rate_bound)
    return 1.5 * math.sqrt(bound), 1.1 * bound


@dataclass(frozen=True)
class SuperTwistingDesign(KnownModelDesign):
    """The design of Levant's super-twisting law on s = x_n + c^T x, model known."""

    c: Sequence[float] | np.ndarray = surface()
    k1: float = number("k1 > 0, the gain of -k1 sig^(1/2)(s) (Levant: 1.5 sqrt(L) for |d'| <= L)")
    k2: float = number("k2 > 0, the gain of w' = -k2 sgn(s) (Levant: 1.1 L)")
    f: ScalarLike = model_function("f", "the model's f(t, x), cancelled")
    b: ScalarLike = model_function("b", "the model's input gain b(t, x), inverted", default=1.0)
    Ts: float = sample_period()
    initial_w: float = number("w(0), the integral term's initial value", real_number, default=0.0)
    discretization: str = discretization()


class SuperTwistingController(KnownModelController[SuperTwistingDesign]):
    """Levant's super-twisting controller at sample period Ts; its parameters are the fields of
    `SuperTwistingDesign`: the surface gains `c` = [c_1, ..., c_{n-1}], the gains `k1` and
    `k2`, the model `f` and `b`, `initial_w` (w(0)), and the `discretization` of the sign.
    """

    design_type = SuperTwistingDesign
    needs = (MODEL, DISTURBANCE_RATE_BOUND)
    law_name = "the super-twisting law"

    def _assemble(self, design: SuperTwistingDesign) -> tuple[LawParts, int]:
        header = {"Ts": design.Ts, "k1": design.k1, "k2": design.k2}
        initial = STATE.pack(w=design.initial_w)
        return self._surface_parts(
            design,
            law=super_twisting_law,
            layout=PARAMS,
            header=header,
            implicit=is_implicit(design.discretization),
            initial_state=initial,
            log_names=("s", "w"),
        )

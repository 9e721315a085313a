"""What the paper's two controllers share: at each sample, estimate $\\dot x_n$, evaluate s
(Eq. 2) and the features phi(y) (Eq. 5), and adapt the weights (Eq. 9 / Eq. 29).

The law's parameters are one flat float64 array, `PARAMS`: a header of scalars, then beta, the
exponents, the flat centres and 1 / (2 omega_i^2), then, only when one of them is on, the
options of a real loop (`OPTIONS`: the regularisation width of the manifold's powers,
`fotsm.manifold.kernels`; the anti-windup of the integrator, `fotsm.controllers.anti_windup`;
a Levant differentiator's stage constants): with them off the vector is the paper's law's
alone, as saved in older controller files. Its state holds the derivative estimator's memory,
the integrator (u2 of Eq. 8) or filter (u of Eq. 23) value, W, then a Levant differentiator's
z_0..z_r. The work array holds y = [x, x_n'] and phi.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import ClassVar, TypeVar

import numpy as np

from fotsm._validation import vector
from fotsm.controllers.anti_windup import AntiWindup, limit_integrator, packed_anti_windup
from fotsm.controllers.base import LawParts
from fotsm.controllers.derivative import (
    ESTIMATOR,
    ESTIMATOR_SIZE,
    MEMORY_NAMES,
    MEMORY_SIZE,
    DerivativeEstimator,
    estimator_arrays,
    estimator_fields,
    measured_sliding_variable,
    regularised_sliding_variable,
)
from fotsm.controllers.design import DeclaredController, Design
from fotsm.errors import ConfigurationError
from fotsm.kernels.jit import kernel
from fotsm.kernels.layout import Block, Layout
from fotsm.kernels.status import NONFINITE_CONTROL, OK
from fotsm.kernels.switching import implicit_sgn, sgn
from fotsm.manifold.surface import FOTSMManifold
from fotsm.networks.rbf import RBFNetwork, adapt_weights, gaussian_features

#: The law's parameters: n, l, Ts, k + eta, Ts / gamma, chi, e^{-chi Ts}, the derivative
#: estimator's (mode, coefficient, initial), then the manifold's and the network's blocks, then
#: the real-loop options (`OPTIONS`; empty when all are off).
PARAMS = Layout(
    "order",
    "nodes",
    "Ts",
    "gain",
    "adapt_rate",
    "chi",
    "filter",
    *ESTIMATOR.fields,
    blocks=(
        Block("beta", "order"),
        Block("alphas", "order"),
        Block("centres", lambda h: int(h["nodes"]) * (int(h["order"]) + 1)),
        Block("inv_two_width_sq", "nodes"),
        Block("options"),
    ),
)
P_ORDER, P_NODES, P_TS, P_GAIN, P_ADAPT_RATE, P_CHI, P_FILTER = PARAMS.offsets(
    "order", "nodes", "Ts", "gain", "adapt_rate", "chi", "filter"
)
#: The real-loop options: the regularisation width, the anti-windup's (mode, Ts / T_t, u_min,
#: u_max), then a Levant differentiator's 2r + 1 stage constants, then, for the implicit sign
#: only, its step h (`IMPLICIT_OPTION`, read by `switching_term`): a vector written before the
#: implicit sign existed is unchanged.
OPTIONS = Layout("width", "sat_mode", "sat_rate", "u_min", "u_max", blocks=(Block("levant_stages"),))
O_WIDTH, O_SAT_MODE, O_SAT_RATE, O_U_MIN, O_U_MAX = OPTIONS.offsets("width", "sat_mode", "sat_rate", "u_min", "u_max")
O_STAGES = OPTIONS.size
IMPLICIT_OPTION = Layout("switching_step")
#: The parameters' layout with the options' entries named by `OPTIONS` (for `Layout.names`).
NAMED_PARAMS = Layout(*PARAMS.fields, blocks=(*PARAMS.blocks[:-1], Block("options", layout=OPTIONS)))
P_ESTIMATOR = PARAMS.offset(ESTIMATOR.fields[0])
HEADER = PARAMS.size
#: The law's state: the derivative estimator's memory, the integrator (u2 of Eq. 8) or filter
#: (u of Eq. 23) value, then the weights W, then a Levant differentiator's z_0..z_r (the block
#: `weights` holds both: its size is not in the state's header).
STATE = Layout(*MEMORY_NAMES, "integral", blocks=(Block("weights"),))
S_INTEGRAL = STATE.offset("integral")
S_WEIGHTS = STATE.size
LOG_NAMES = ("s", "network_output", "weight_norm")


@kernel
def adaptive_fotsm_update(z, params, state, work):  # type: ignore[no-untyped-def]
    """One sample of the shared part; returns (s, sum_i beta_i sig^alpha_i(x_i), W^T phi)."""
    n = int(params[P_ORDER])
    nodes = int(params[P_NODES])
    beta = params[HEADER : HEADER + n]
    alphas = params[HEADER + n : HEADER + 2 * n]
    start = HEADER + 2 * n
    centres = params[start : start + nodes * (n + 1)]
    inv_two_width_sq = params[start + nodes * (n + 1) : start + nodes * (n + 2)]
    x = z[:n]
    estimator = params[P_ESTIMATOR : P_ESTIMATOR + ESTIMATOR_SIZE]
    options = params[start + nodes * (n + 2) :]
    if options.size == 0:
        xn_dot, terms, s = measured_sliding_variable(x, state[:MEMORY_SIZE], params[P_TS], estimator, beta, alphas)
    else:
        xn_dot, terms, s = regularised_sliding_variable(
            x,
            state[:MEMORY_SIZE],
            params[P_TS],
            estimator,
            beta,
            alphas,
            options[O_WIDTH],
            options[O_STAGES:],
            state[S_WEIGHTS + nodes :],
        )
    y = work[: n + 1]
    for i in range(n):
        y[i] = x[i]
    y[n] = xn_dot
    phi = work[n + 1 : n + 1 + nodes]
    gaussian_features(y, centres, inv_two_width_sq, phi)  # Eq. (5)
    output = adapt_weights(state[S_WEIGHTS : S_WEIGHTS + nodes], phi, s, params[P_ADAPT_RATE])  # Eq. (9), (29)
    return s, terms, output


@kernel
def all_finite(values):  # type: ignore[no-untyped-def]
    """Whether every entry is finite (a loop: numba compiles it, not all() of a generator)."""
    for value in values:  # noqa: SIM110
        if not np.isfinite(value):
            return False
    return True


@kernel
def real_loop_options(params):  # type: ignore[no-untyped-def]
    """The law's `OPTIONS` entries (empty when every real-loop option is off)."""
    n = int(params[P_ORDER])
    return params[HEADER + 2 * n + int(params[P_NODES]) * (n + 2) :]


@kernel
def anti_windup_on(params):  # type: ignore[no-untyped-def]
    """Whether the law limits its output and its integrator."""
    options = real_loop_options(params)
    return options.size > 0 and options[O_SAT_MODE] != 0.0


@kernel
def switching_term(s, params, state):  # type: ignore[no-untyped-def]
    """The law's sign of s: sgn(s) explicit (Eqs. 8, 28), or implicit the selection
    $\\operatorname{proj}_{[-1,1]}(s / h)$ of $\\operatorname{Sgn}(s - h\\zeta)$, h the entry after
    the Levant stages (2r + 1 of them for the r + 1 entries z of the state after W) when there is
    one (docs/digital-sliding-mode.md)."""
    options = real_loop_options(params)
    levant = state.size - S_WEIGHTS - int(params[P_NODES])
    at = O_STAGES + (2 * levant - 1 if levant > 0 else 0)
    if options.size > at:
        return implicit_sgn(s, options[at])
    return sgn(s)


@kernel
def limited_output(previous, offset, slope, params, state, u):  # type: ignore[no-untyped-def]
    """With anti-windup on: u = the limited output offset + slope I and the integrator I kept
    from winding up, from I_{k-1} = `previous` and the law's update in state (`limit_integrator`)."""
    options = real_loop_options(params)
    state[S_INTEGRAL], u[0] = limit_integrator(
        previous, state[S_INTEGRAL], offset, slope, options[O_SAT_MODE], options[O_SAT_RATE], options[O_U_MIN], options[O_U_MAX]
    )


@kernel
def finish_sample(s, output, params, state, u, log):  # type: ignore[no-untyped-def]
    """Log s, W^T phi and |W|; the status of the control just written to u."""
    norm_sq = 0.0
    for i in range(S_WEIGHTS, S_WEIGHTS + int(params[P_NODES])):
        norm_sq += state[i] * state[i]
    log[0] = s
    log[1] = output
    log[2] = np.sqrt(norm_sq)
    return OK if np.isfinite(u[0]) else NONFINITE_CONTROL


def fitted_network(manifold: FOTSMManifold, network: RBFNetwork | None) -> RBFNetwork:
    """`network`, or the default layout (`RBFNetwork.evenly_spaced(n + 1)`), on the input
    y = [x_1..x_n, x_n'] of the manifold's order n."""
    n = manifold.order
    net = RBFNetwork.evenly_spaced(n + 1) if network is None else network
    if net.dim != n + 1:
        raise ConfigurationError(
            f"the network's input y = [x_1..x_{n}, x_{n}'] has {n + 1} entries, but the network has dim {net.dim}"
        )
    return net


def adaptive_law_parts(
    law: object,
    manifold: FOTSMManifold,
    network: RBFNetwork | None,
    *,
    Ts: float,
    k_eta: float,
    gamma: float,
    chi: float,
    derivative: DerivativeEstimator,
    initial_integral: float,
    initial_weights: object,
    integral_name: str,
    anti_windup: AntiWindup | None = None,
    switching_step: float = 0.0,
    prepare: object = None,
    prepare_params: np.ndarray | None = None,
    extra_inputs: int = 0,
) -> tuple[LawParts, RBFNetwork]:
    """Pack the shared design (checked by the kind's declaration) for `law`; `integral_name`
    names the integrator or filter entry of the state, `switching_step` is the implicit sign's h
    (0: explicit), `extra_inputs` counts the entries of z after x (the model's f and b)."""
    n = manifold.order
    net = fitted_network(manifold, network)
    period = float(Ts)
    nodes = net.n_nodes
    weights = np.zeros(nodes) if initial_weights is None else vector("initial_weights", initial_weights, nodes)
    centres, inv_two_width_sq = net.packed()
    stages, levant_size = estimator_arrays(derivative)
    sat_mode, sat_rate, u_min, u_max = packed_anti_windup(anti_windup, period)
    any_option = manifold.width > 0 or anti_windup is not None or levant_size > 0 or switching_step > 0
    implicit = IMPLICIT_OPTION.pack(switching_step=switching_step) if switching_step > 0 else np.zeros(0)
    options = OPTIONS.pack(
        width=manifold.width,
        sat_mode=sat_mode,
        sat_rate=sat_rate,
        u_min=u_min,
        u_max=u_max,
        levant_stages=stages,
    )
    params = PARAMS.pack(
        order=n,
        nodes=nodes,
        Ts=period,
        gain=float(k_eta),
        adapt_rate=period / float(gamma),
        chi=chi,
        filter=np.exp(-chi * period),
        **estimator_fields(derivative, period, levant=True),
        beta=manifold.beta,
        alphas=manifold.alphas,
        centres=centres,
        inv_two_width_sq=inv_two_width_sq,
        options=np.concatenate([options, implicit]) if any_option else np.zeros(0),
    )
    state = STATE.pack(
        **dict.fromkeys(MEMORY_NAMES, 0.0),
        integral=float(initial_integral),
        weights=np.concatenate([weights, np.zeros(levant_size)]),
    )
    parts = LawParts(
        law=law,  # type: ignore[arg-type]
        params=params,
        initial_state=state,
        work_size=n + 1 + nodes,
        log_names=LOG_NAMES,
        n_inputs=1,
        prepare=prepare,  # type: ignore[arg-type]
        prepare_params=np.zeros(0) if prepare_params is None else prepare_params,
        z_size=n + extra_inputs,
        param_names=NAMED_PARAMS.names(params),
        state_names=(
            *MEMORY_NAMES,
            integral_name,
            *(f"W{i}" for i in range(1, nodes + 1)),
            *(f"levant_z{i}" for i in range(levant_size)),
        ),
    )
    return parts, net


class PaperLawDesign(Design):
    """What the designs of the paper's two laws share: the network on y = [x, x_n'] of the
    manifold's order (the default layout when None is given)."""

    manifold: FOTSMManifold
    network: RBFNetwork | None
    k_eta: float
    gamma: float
    Ts: float
    derivative: DerivativeEstimator
    initial_weights: object
    anti_windup: AntiWindup | None

    def _check_together(self) -> None:
        self._resolve(network=fitted_network(self.manifold, self.network))


P = TypeVar("P", bound=PaperLawDesign)


class AdaptiveFOTSMController(DeclaredController[P]):
    """Base of the paper's two controllers: a manifold, a network and its adapted weights.

    A subclass names its `law` kernel and its `integral` (the design field of the integrator's
    or filter's initial value, and its state entry's name); `_model_input` gives the `prepare`
    step of a law that knows the model.
    """

    law: ClassVar[Callable[..., int]]
    integral: ClassVar[tuple[str, str]]
    manifold: FOTSMManifold
    network: RBFNetwork

    def _assemble(self, design: P) -> tuple[LawParts, int]:
        initial, name = self.integral
        prepare, extra_inputs = self._model_input(design)
        parts, self.network = adaptive_law_parts(
            self.law,
            design.manifold,
            design.network,
            Ts=design.Ts,
            k_eta=design.k_eta,
            gamma=design.gamma,
            chi=float(getattr(design, "chi", 0.0)),
            derivative=design.derivative,
            initial_integral=float(getattr(design, initial)),
            initial_weights=design.initial_weights,
            integral_name=name,
            anti_windup=design.anti_windup,
            switching_step=self._switching_step(design),
            prepare=prepare,
            extra_inputs=extra_inputs,
        )
        self.manifold = design.manifold
        return parts, design.manifold.order

    def _model_input(self, design: P) -> tuple[object, int]:
        """(the `prepare` step, the entries of z after x): none for a law that reads x alone."""
        return None, 0

    def _switching_step(self, design: P) -> float:
        """The implicit sign's h (docs/digital-sliding-mode.md), 0.0 for the explicit sign."""
        return 0.0

    @property
    def network_output(self) -> float:
        """$\\hat W^T\\varphi(y)$ at the last sample: the network's estimate of rho."""
        return self.signal("network_output")

    @property
    def weights(self) -> np.ndarray:
        """A copy of the current weights W."""
        return self._state[S_WEIGHTS : S_WEIGHTS + self.network.n_nodes].copy()

"""The design rule of `fotsm compare`: which controllers run against the paper's on the plant of
one paper case, and with what gains.

The matched design for Case N (`matched_design`), with K the switching gain k + eta of the
paper's Case N controller (3, 40, 3, 50):

- every full-order law uses the paper's beta and alpha; the "linear" rows the same beta with
  every alpha_i = 1 (Remark 6);
- the relative-degree-one surfaces (linear SMC, super-twisting) take the n - 1 slowest poles
  of beta, and the linear SMC's reaching term q s the remaining one, so that its linearised
  loop has the poles of beta; the NTSM (n = 2 only) takes the slowest pole and p/q = 2 - alpha,
  so that on s = 0 x_2 ~ x_1^(q/p), as on the full-order manifold;
- every baseline switches with the same gain K: linear SMC, NTSM, Feng (k_d + k_T + eta = K
  with the true bounds and T = chi of the paper's model-free law), super-twisting k2 = K with
  Levant's k1 = 1.5 sqrt(K / 1.1); the boundary layer is K / (10 p_max) wide, so that its
  linear gain is 10 times the fastest pole p_max;
- the continuous twisting algorithm's output sigma = x_(n-1) + c^T x takes the n - 2 slowest
  poles of beta (sigma = x_1 for n = 2), and its gains the usual set for L = K / 1.1, as
  super-twisting's do: k1 = 7 L^(2/3), k2 = 5 L^(1/2), k3 = 2.3 L and k4 = 1.1 L = K;
- the paper's controllers keep the gains of Tables 1-3; the paper's other law runs with its
  own gains and again with k + eta = K;
- every controller that needs the model gets the paper's f and b: on another plant
  (`--plant`), that model is wrong, and the model-free law is the only one unaffected.

Each design also states the disturbances its theory tolerates at its gain
(`DisturbanceLimit`), which the disturbance sweep sets against what it measures.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, get_type_hints

import numpy as np

from fotsm.catalog.controllers import REGISTRY
from fotsm.catalog.paper import CONTROLLER_KINDS, paper_design
from fotsm.catalog.plants import BUILTIN_PLANTS, builtin_plant
from fotsm.controllers.baselines.continuous_twisting import continuous_twisting_gains
from fotsm.controllers.baselines.super_twisting import levant_gains
from fotsm.errors import ConfigurationError
from fotsm.manifold.hurwitz import beta_from_poles, closed_loop_poles
from fotsm.systems.paper import paper_plant
from fotsm.systems.sinusoidal import SinusoidallyDisturbedChain

PAPER_PLANT = "paper"
LAYER_BANDWIDTH_RATIO = 10.0


@dataclass(frozen=True)
class DisturbanceLimit:
    """The disturbances d = A sin(omega t) a design's theory tolerates: A factor(omega) < limit."""

    text: str
    factor: Callable[[float], float]
    limit: float

    def admits(self, amplitude: float, frequency: float) -> bool:
        """Whether the theory guarantees convergence for this disturbance."""
        return amplitude * self.factor(frequency) < self.limit

    def amplitude_limit(self, frequency: float) -> float:
        """The largest amplitude admitted at this frequency."""
        return self.limit / self.factor(frequency)


@dataclass(frozen=True)
class Contender:
    """One controller of a comparison: a registry kind, its plain parameters, why these."""

    label: str
    kind: str
    params: dict[str, Any]
    design: str
    limit: DisturbanceLimit

    @property
    def needs(self) -> tuple[str, ...]:
        """What the controller must know besides x."""
        return REGISTRY[self.kind].needs


@dataclass(frozen=True)
class MatchedDesign:
    """The contenders of a case, with the rule that chose their gains."""

    case: int
    switching_gain: float
    rule: tuple[str, ...]
    contenders: tuple[Contender, ...]


def comparison_plant(case: int, plant_name: str = PAPER_PLANT) -> SinusoidallyDisturbedChain:
    """The plant of Case `case` ("paper"), or a built-in plant of the same order whose
    disturbance bounds are known (a `SinusoidallyDisturbedChain`, such as "mismatch-2nd-order")."""
    order = len(paper_design(case)["beta"])
    if plant_name == PAPER_PLANT:
        return paper_plant(order)
    if plant_name not in BUILTIN_PLANTS:
        accepted = [name for name in sorted(BUILTIN_PLANTS) if _is_comparable(name, order)]
        raise ConfigurationError(
            f"plant must be {PAPER_PLANT!r} or one of {', '.join(accepted)} for Case {case}; got {plant_name!r}"
        )
    plant = builtin_plant(plant_name)
    if not isinstance(plant, SinusoidallyDisturbedChain):
        raise ConfigurationError(
            f"plant {plant_name!r} states no disturbance bounds, which the matched design needs; use "
            f"{PAPER_PLANT!r} for the paper's plant of Case {case}"
        )
    if plant.n_states != order:
        raise ConfigurationError(f"plant {plant_name!r} has {plant.n_states} states, but Case {case} is of order {order}")
    return plant


def _is_comparable(name: str, order: int) -> bool:
    """Whether the built-in plant `name` can stand in for the paper's plant of a case of this
    order (built only when its factory's return type says it may: building costs seconds)."""
    made = get_type_hints(BUILTIN_PLANTS[name]).get("return")
    if not (isinstance(made, type) and issubclass(made, SinusoidallyDisturbedChain)):
        return False
    return bool(builtin_plant(name).n_states == order)


def _pole_split(beta: list[float]) -> tuple[np.ndarray, float, float, float]:
    """(c of the n - 1 slowest poles, the fastest pole q, the slowest pole, p_max) of beta."""
    poles = closed_loop_poles(beta)  # most negative real part first
    if abs(poles[0].imag) > 1e-9 * abs(poles[0]):
        raise ConfigurationError(f"the fastest pole of beta = {beta} is complex; the matched design needs it real")
    return beta_from_poles(poles[1:]), float(-poles[0].real), float(-poles[-1].real), float(np.max(np.abs(poles)))


def _rate(frequency: float) -> float:
    return frequency


def _amplitude(frequency: float) -> float:
    return 1.0


def _filtered(pole: float) -> Callable[[float], float]:
    return lambda frequency: math.hypot(frequency, pole)


def matched_design(case: int, plant: SinusoidallyDisturbedChain) -> MatchedDesign:
    """The contenders on `plant` for Case `case`, with gains by the rule of this module."""
    own = paper_design(case)
    n = plant.n_states
    model_based_case, model_free_case = (1, 2) if n == 2 else (3, 4)
    gain = own["k_eta"]
    beta = list(own["beta"])
    alpha = own["alpha"]
    manifold = {"alpha": alpha, "beta": beta}
    model_plant = paper_plant(n)
    model = {"f": model_plant.f.source, "b": model_plant.b.source}
    c, q, slowest, fastest = _pole_split(beta)
    chi = paper_design(model_free_case)["chi"]
    k_d, k_T = plant.disturbance_rate_bound, chi * plant.disturbance_bound
    k1, k2 = levant_gains(gain / 1.1)
    twisting = continuous_twisting_gains(gain / 1.1)
    output = beta_from_poles(closed_loop_poles(beta)[2:]) if n > 2 else np.zeros(0)
    layer = gain / (LAYER_BANDWIDTH_RATIO * fastest)
    ratio = 2 - alpha

    def paper_rows(kind: str, design_case: int) -> list[Contender]:
        declared = REGISTRY[kind].allowed
        gains: dict[str, Any] = {
            key: value for key, value in paper_design(design_case).items() if key in declared - set(manifold)
        }
        extra = model if model.keys() <= declared else {}
        k = gains["k_eta"]
        limit = (
            DisturbanceLimit("A omega < k + eta", _rate, k)
            if kind == "model-based"
            else DisturbanceLimit("at rest: A sqrt(omega^2 + chi^2) < chi (k + eta)", _filtered(chi), chi * k)
        )
        rows = [
            Contender(f"{kind} (paper)", kind, {**manifold, **gains, **extra}, f"Case {design_case} gains", limit),
            Contender(
                f"{kind}, linear",
                f"{kind}-linear",
                {"beta": beta, **gains, **extra},
                f"Case {design_case} gains, alpha_i = 1",
                limit,
            ),
        ]
        if k != gain:
            matched_limit = DisturbanceLimit(limit.text, limit.factor, limit.limit * gain / k)
            rows.append(
                Contender(
                    f"{kind}, k+eta = {gain:g}",
                    kind,
                    {**manifold, **gains, "k_eta": gain, **extra},
                    f"Case {design_case} gains but k + eta = K",
                    matched_limit,
                )
            )
        return rows

    own_kind = CONTROLLER_KINDS[case]
    other_kind, other_case = ("model-free", model_free_case) if own_kind == "model-based" else ("model-based", model_based_case)
    contenders = paper_rows(own_kind, case) + paper_rows(other_kind, other_case)
    contenders += [
        Contender(
            "feng-2014",
            "feng-2014",
            {**manifold, "T": chi, "k_d": k_d, "k_T": k_T, "eta": gain - k_d - k_T, **model},
            f"T = {chi:g}, k_d = {k_d:g}, k_T = {k_T:g}, eta = {gain - k_d - k_T:g}",
            DisturbanceLimit("A sqrt(omega^2 + T^2) < K", _filtered(chi), gain),
        ),
        Contender(
            "linear-smc",
            "linear-smc",
            {"c": c.tolist(), "q": q, "K": gain, **model},
            f"c = {format_vector(c)}, q = {q:g}, K = {gain:g}",
            DisturbanceLimit("A < K", _amplitude, gain),
        ),
        Contender(
            "linear-smc-sat",
            "linear-smc-sat",
            {"c": c.tolist(), "q": q, "K": gain, "boundary_layer": layer, **model},
            f"c = {format_vector(c)}, q = {q:g}, K = {gain:g}, phi = {layer:.3g}",
            DisturbanceLimit("A < K", _amplitude, gain),
        ),
    ]
    if n == 2:
        contenders.append(
            Contender(
                "ntsm",
                "ntsm",
                {"beta": slowest, "p": ratio.numerator, "q": ratio.denominator, "K": gain, **model},
                f"beta = {slowest:g}, p/q = {ratio}, K = {gain:g}",
                DisturbanceLimit("A < K", _amplitude, gain),
            )
        )
    contenders.append(
        Contender(
            "super-twisting",
            "super-twisting",
            {"c": c.tolist(), "k1": k1, "k2": k2, **model},
            f"c = {format_vector(c)}, k1 = {k1:.3g}, k2 = {k2:g}",
            DisturbanceLimit("A omega < k2 / 1.1", _rate, k2 / 1.1),
        )
    )
    contenders.append(
        Contender(
            "continuous-twisting",
            "continuous-twisting",
            {"c": output.tolist(), **dict(zip(("k1", "k2", "k3", "k4"), twisting, strict=True)), **model},
            f"c = {format_vector(output)}, k1..k4 = {', '.join(f'{k:.3g}' for k in twisting)}",
            DisturbanceLimit("A omega < k4 / 1.1", _rate, twisting[3] / 1.1),
        )
    )
    rule = (
        f"K = {gain:g}: the switching gain k + eta of the paper's Case {case} controller, used by every baseline",
        f"full-order manifold of Case {case}: beta = {format_vector(beta)}, alpha = {alpha} ('linear': every alpha_i = 1, Remark 6)",
        f"surface s = x_n + c^T x of the n - 1 slowest poles of beta (c = {format_vector(c)}); the linear SMC's reaching term "
        f"q s takes the fastest pole (q = {q:g})"
        + (f"; NTSM: beta = {slowest:g} (the slowest pole), p/q = 2 - alpha = {ratio}" if n == 2 else ""),
        f"Feng: T = chi = {chi:g}, the true bounds k_d = sup|d'| = {k_d:g} and k_T = T sup|d| = {k_T:g} of the plant, eta = K - k_d - k_T",
        f"super-twisting: k2 = K, k1 = 1.5 sqrt(K / 1.1) (Levant's tuning for L = K / 1.1); boundary layer phi = K / (10 p_max) = {layer:.3g}",
        f"continuous twisting: sigma on the n - 2 slowest poles of beta (c = {format_vector(output)}); k1..k4 = 7 L^(2/3), "
        "5 L^(1/2), 2.3 L, 1.1 L for L = K / 1.1, so k4 = K",
        "the paper's controllers keep the gains of Tables 1-3; the paper's other law also runs with k + eta = K",
        f"the model f, b given to every controller that needs it is the paper's ({model_plant.name})",
    )
    return MatchedDesign(case, gain, rule, tuple(contenders))


def format_vector(values: Any) -> str:
    return "[" + ", ".join(f"{float(v):g}" for v in values) + "]"

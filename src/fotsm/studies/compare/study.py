"""`fotsm compare`: the paper's controllers against the controllers they improve on, side by side
on the plant of one paper case, on the same engine, with gains matched by one stated rule.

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
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from fotsm import _io
from fotsm.catalog.controllers import REGISTRY, build_controller
from fotsm.catalog.paper import (
    CONTROLLER_KINDS,
    DEFAULT_TS,
    HORIZON,
    INITIAL_STATES,
    paper_design,
)
from fotsm.catalog.plants import BUILTIN_PLANTS, builtin_plant
from fotsm.controllers.baselines.super_twisting import levant_gains
from fotsm.errors import ConfigurationError, SimulationError
from fotsm.manifold.hurwitz import beta_from_poles, closed_loop_poles
from fotsm.metrics.summary import RunMetrics, summarize
from fotsm.simulation.engine import simulate
from fotsm.simulation.experiment import Experiment
from fotsm.simulation.result import SimulationResult
from fotsm.studies.compare.figures import overlay_figures
from fotsm.systems.sinusoidal import SinusoidallyDisturbedChain, paper_plant

TOLERANCES = (1e-2, 1e-3)
#: |s| below which a run counts as reached (`metrics.summarize`).
S_TOLERANCE = 5e-2
#: A run whose max |x_i| exceeds this (from |x(0)| <= 1) is stopped as diverged.
DIVERGENCE_BOUND = 100.0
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


@dataclass(frozen=True)
class Outcome:
    """One contender's run: the result (partial when it stopped), its metrics, or why it stopped."""

    contender: Contender
    result: SimulationResult
    metrics: RunMetrics | None
    failure: str | None

    def as_json(self) -> dict[str, Any]:
        """The record of `fotsm compare --json`; inf (never settled) and missing values become null."""
        record: dict[str, Any] = {"name": self.contender.label, "kind": self.contender.kind}
        m = self.metrics
        values = {
            "t_conv_1e-2": m.convergence_time(1e-2) if m else None,
            "t_conv_1e-3": m.convergence_time(1e-3) if m else None,
            "reaching_time": m.reaching_time if m else None,
            "chattering": m.total_variation_rate if m else None,
            "high_frequency_share": m.high_frequency_share if m else None,
            "max_abs_u": m.max_abs_u if m else None,
            "control_energy": m.control_energy if m else None,
            "residual_band": m.residual_band if m else None,
        }
        record.update({key: finite_or_none(value) for key, value in values.items()})
        record["needs"] = list(self.contender.needs)
        record["failure"] = self.failure
        return record


@dataclass(frozen=True)
class Comparison:
    """A comparison on the plant of one case: the design, the outcomes, the run settings."""

    design: MatchedDesign
    plant_name: str
    plant_description: str
    x0: tuple[float, ...]
    Ts: float
    T: float
    outcomes: list[Outcome] = field(default_factory=list)

    @property
    def stem(self) -> str:
        """The file name stem of the comparison's outputs."""
        return output_stem("compare", self.design.case, self.plant_name)

    def as_json(self) -> dict[str, Any]:
        """`{"case": N, "plant": ..., "gain_rule": [...], "controllers": [...]}`."""
        return {
            "case": self.design.case,
            "plant": self.plant_name,
            "Ts": self.Ts,
            "T": self.T,
            "switching_gain": self.design.switching_gain,
            "gain_rule": list(self.design.rule),
            "controllers": [o.as_json() for o in self.outcomes],
        }


def output_stem(study: str, case: int, plant_name: str) -> str:
    """`<study>_case<N>`, with `_<plant>` unless the plant is the paper's."""
    suffix = "" if plant_name == PAPER_PLANT else f"_{plant_name}"
    return f"{study}_case{case}{suffix}"


def finite_or_none(value: float | None) -> float | None:
    """None for a missing, infinite or NaN value (JSON null), else the value."""
    return None if value is None or not math.isfinite(value) else float(value)


def comparison_plant(case: int, plant_name: str = PAPER_PLANT) -> SinusoidallyDisturbedChain:
    """The plant of Case `case` ("paper"), or a built-in plant of the same order whose
    disturbance bounds are known (a `SinusoidallyDisturbedChain`, such as "mismatch-2nd-order")."""
    order = len(paper_design(case)["beta"])  # type: ignore[arg-type]
    if plant_name == PAPER_PLANT:
        return paper_plant(order)
    if plant_name not in BUILTIN_PLANTS:
        raise ConfigurationError(
            f"plant must be {PAPER_PLANT!r} or one of {', '.join(sorted(BUILTIN_PLANTS))}; got {plant_name!r}"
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
    gain = float(own["k_eta"])  # type: ignore[arg-type]
    beta = list(own["beta"])  # type: ignore[call-overload]
    alpha = Fraction(own["alpha"])  # type: ignore[arg-type]
    manifold = {"alpha": alpha, "beta": beta}
    model_plant = paper_plant(n)
    model = {"f": model_plant.f.source, "b": model_plant.b.source}
    c, q, slowest, fastest = _pole_split(beta)
    chi = float(paper_design(model_free_case)["chi"])  # type: ignore[arg-type]
    k_d, k_T = plant.disturbance_rate_bound, chi * plant.disturbance_bound
    k1, k2 = levant_gains(gain / 1.1)
    layer = gain / (LAYER_BANDWIDTH_RATIO * fastest)
    ratio = 2 - alpha

    def paper_rows(kind: str, design_case: int) -> list[Contender]:
        design = paper_design(design_case)
        gains = {key: design[key] for key in ("k_eta", "gamma", "chi") if key in design}
        extra = model if kind == "model-based" else {}
        k = float(gains["k_eta"])  # type: ignore[arg-type]
        limit = (
            DisturbanceLimit("A omega < k + eta", _rate, k) if kind == "model-based"
            else DisturbanceLimit("at rest: A sqrt(omega^2 + chi^2) < chi (k + eta)", _filtered(chi), chi * k)
        )
        rows = [
            Contender(f"{kind} (paper)", kind, {**manifold, **gains, **extra}, f"Case {design_case} gains", limit),
            Contender(f"{kind}, linear", f"{kind}-linear", {"beta": beta, **gains, **extra}, f"Case {design_case} gains, alpha_i = 1", limit),
        ]
        if k != gain:
            matched_limit = DisturbanceLimit(limit.text, limit.factor, limit.limit * gain / k)
            rows.append(
                Contender(f"{kind}, k+eta = {gain:g}", kind, {**manifold, **gains, "k_eta": gain, **extra}, f"Case {design_case} gains but k + eta = K", matched_limit)
            )
        return rows

    own_kind = CONTROLLER_KINDS[case]
    other_kind, other_case = (("model-free", model_free_case) if own_kind == "model-based" else ("model-based", model_based_case))
    contenders = paper_rows(own_kind, case) + paper_rows(other_kind, other_case)
    contenders += [
        Contender(
            "feng-2014", "feng-2014",
            {**manifold, "T": chi, "k_d": k_d, "k_T": k_T, "eta": gain - k_d - k_T, **model},
            f"T = {chi:g}, k_d = {k_d:g}, k_T = {k_T:g}, eta = {gain - k_d - k_T:g}",
            DisturbanceLimit("A sqrt(omega^2 + T^2) < K", _filtered(chi), gain),
        ),
        Contender(
            "linear-smc", "linear-smc", {"c": c.tolist(), "q": q, "K": gain, **model},
            f"c = {_fmt(c)}, q = {q:g}, K = {gain:g}", DisturbanceLimit("A < K", _amplitude, gain),
        ),
        Contender(
            "linear-smc-sat", "linear-smc-sat", {"c": c.tolist(), "q": q, "K": gain, "boundary_layer": layer, **model},
            f"c = {_fmt(c)}, q = {q:g}, K = {gain:g}, phi = {layer:.3g}", DisturbanceLimit("A < K", _amplitude, gain),
        ),
    ]
    if n == 2:
        contenders.append(
            Contender(
                "ntsm", "ntsm", {"beta": slowest, "p": ratio.numerator, "q": ratio.denominator, "K": gain, **model},
                f"beta = {slowest:g}, p/q = {ratio}, K = {gain:g}", DisturbanceLimit("A < K", _amplitude, gain),
            )
        )
    contenders.append(
        Contender(
            "super-twisting", "super-twisting", {"c": c.tolist(), "k1": k1, "k2": k2, **model},
            f"c = {_fmt(c)}, k1 = {k1:.3g}, k2 = {k2:g}", DisturbanceLimit("A omega < k2 / 1.1", _rate, k2 / 1.1),
        )
    )
    rule = (
        f"K = {gain:g}: the switching gain k + eta of the paper's Case {case} controller, used by every baseline",
        f"full-order manifold of Case {case}: beta = {_fmt(beta)}, alpha = {alpha} ('linear': every alpha_i = 1, Remark 6)",
        f"surface s = x_n + c^T x of the n - 1 slowest poles of beta (c = {_fmt(c)}); the linear SMC's reaching term "
        f"q s takes the fastest pole (q = {q:g})" + (f"; NTSM: beta = {slowest:g} (the slowest pole), p/q = 2 - alpha = {ratio}" if n == 2 else ""),
        f"Feng: T = chi = {chi:g}, the true bounds k_d = sup|d'| = {k_d:g} and k_T = T sup|d| = {k_T:g} of the plant, eta = K - k_d - k_T",
        f"super-twisting: k2 = K, k1 = 1.5 sqrt(K / 1.1) (Levant's tuning for L = K / 1.1); boundary layer phi = K / (10 p_max) = {layer:.3g}",
        "the paper's controllers keep the gains of Tables 1-3; the paper's other law also runs with k + eta = K",
        f"the model f, b given to every controller that needs it is the paper's ({model_plant.name})",
    )
    return MatchedDesign(case, gain, rule, tuple(contenders))


def _fmt(values: Any) -> str:
    return "[" + ", ".join(f"{float(v):g}" for v in values) + "]"


def run_controller(controller: Any, plant: Any, x0: Any, T: float) -> tuple[SimulationResult, str | None]:
    """Simulate; the result and None, or the partial result and why the run stopped."""
    try:
        return simulate(Experiment(plant, controller, x0, T), divergence_bound=DIVERGENCE_BOUND), None
    except SimulationError as error:
        return error.result, str(error)  # type: ignore[attr-defined]


def run_contender(contender: Contender, plant: Any, x0: Any, Ts: float, T: float) -> Outcome:
    """Build and run one contender; its metrics unless the run stopped."""
    controller = build_controller(contender.kind, plant, Ts, **contender.params)
    result, failure = run_controller(controller, plant, x0, T)
    metrics = None if failure else summarize(result, TOLERANCES, S_TOLERANCE)
    return Outcome(contender, result, metrics, failure)


def compare(
    case: int,
    plant_name: str = PAPER_PLANT,
    Ts: float = DEFAULT_TS,
    T: float = HORIZON,
    on_progress: Callable[[int, int], None] | None = None,
) -> Comparison:
    """Run every contender of Case `case` on the plant `plant_name`; `on_progress(done, total)`
    after each run."""
    plant = comparison_plant(case, plant_name)
    design = matched_design(case, plant)
    x0 = tuple(INITIAL_STATES[plant.n_states])
    comparison = Comparison(design, plant_name, plant.name, x0, Ts, T)
    for contender in design.contenders:
        comparison.outcomes.append(run_contender(contender, plant, x0, Ts, T))
        if on_progress is not None:
            on_progress(len(comparison.outcomes), len(design.contenders))
    return comparison


def format_time(value: float | None) -> str:
    """A time in s, or "never" when the signal had not settled."""
    return "never" if value is None or math.isinf(value) else f"{value:.3f}"


def needs_text(needs: tuple[str, ...]) -> str:
    """What a controller must know, in words, for a markdown table cell."""
    return markdown_cell("; ".join(needs) if needs else "nothing (x only)")


def markdown_cell(text: str) -> str:
    """`text` with its pipes escaped, so that it stays in its table cell."""
    return text.replace("|", "\\|")


def stopped_text(outcome: Outcome) -> str:
    """When and why a run stopped, e.g. "stopped at t = 4.37 s: the state diverged"."""
    reason = (outcome.failure or "").split(":")[0]
    return markdown_cell(f"stopped at t = {outcome.result.t[-1]:.3g} s: {reason}")


def render_table(comparison: Comparison) -> str:
    """The markdown table of the outcomes."""
    lines = [
        "| controller | needs | t_conv 1e-2 (s) | t_conv 1e-3 (s) | reaching (s) | chattering TV (1/s) | HF share | max abs u | energy | band |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for o in comparison.outcomes:
        m = o.metrics
        if m is None:
            lines.append(f"| {o.contender.label} | {needs_text(o.contender.needs)} | {stopped_text(o)} | | | | | | | |")
            continue
        lines.append(
            f"| {o.contender.label} | {needs_text(o.contender.needs)} | {format_time(m.convergence_time(1e-2))} | "
            f"{format_time(m.convergence_time(1e-3))} | {format_time(m.reaching_time)} | {m.total_variation_rate:.3g} | "
            f"{m.high_frequency_share:.2g} | {m.max_abs_u:.3g} | {m.control_energy:.3g} | {m.residual_band:.2g} |"
        )
    return "\n".join(lines)


def render_report(comparison: Comparison, figures: list[str]) -> str:
    """The comparison's markdown report: the rule, the table, the figures."""
    design = comparison.design
    lines = [
        f"# Case {design.case}: the paper's controllers against the baselines",
        "",
        f"Plant: {comparison.plant_description}; x(0) = {_fmt(comparison.x0)}, "
        f"Ts = {comparison.Ts:g} s, T = {comparison.T:g} s, the same compiled engine for every controller.",
        "",
        "## Gain rule",
        "",
        *[f"- {line}" for line in design.rule],
        "",
        "## Results",
        "",
        render_table(comparison),
        "",
        "t_conv (tol): the last time max_i |x_i| >= tol; reaching: the last time |s| >= "
        f"{S_TOLERANCE:g} (each controller's own s); chattering TV: total variation of u per second; HF share: energy of "
        "u - mean(u) above 50 Hz; energy: integral of u^2; band: max_i |x_i| over the last 20% of the run. "
        f"A run whose state leaves |x| < {DIVERGENCE_BOUND:g} is stopped.",
        "",
        "## Designs",
        "",
        *[f"- {c.label}: {c.design}" for c in design.contenders],
        "",
        "## Figures",
        "",
        *[f"![{name}]({name})" for name in figures],
        "",
    ]
    return "\n".join(lines)


def write_comparison(comparison: Comparison, out_dir: str | Path) -> list[Path]:
    """The overlay figures of x, u and s and the markdown report, atomically; their paths."""
    folder = Path(out_dir)
    paths = []
    names = []
    runs = [(o.contender.label, o.result) for o in comparison.outcomes]
    title = f"Case {comparison.design.case} ({comparison.plant_description})"
    for suffix, figure in overlay_figures(runs, title).items():
        path = folder / f"{comparison.stem}_{suffix}.png"
        _io.save_figure(figure, path, dpi=110)
        paths.append(path)
        names.append(path.name)
    report = folder / f"{comparison.stem}.md"
    _io.write_text(report, render_report(comparison, names))
    return [*paths, report]

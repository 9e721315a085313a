"""Running a comparison: every contender of a matched design (`compare.design`) on the plant of
one case, on the same compiled engine; its metrics, or why its run stopped.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from fotsm._io import finite_or_none
from fotsm.catalog.controllers import build_controller
from fotsm.catalog.paper import DEFAULT_TS, HORIZON, INITIAL_STATES
from fotsm.errors import SimulationError
from fotsm.metrics.summary import RunMetrics, summarize
from fotsm.simulation.engine import simulate
from fotsm.simulation.experiment import Experiment
from fotsm.simulation.result import SimulationResult
from fotsm.studies.compare.design import (
    PAPER_PLANT,
    Contender,
    MatchedDesign,
    comparison_plant,
    matched_design,
)

TOLERANCES = (1e-2, 1e-3)
#: |s| below which a run counts as reached (`metrics.summarize`).
S_TOLERANCE = 5e-2
#: A run whose max |x_i| exceeds this (from |x(0)| <= 1) is stopped as diverged.
DIVERGENCE_BOUND = 100.0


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

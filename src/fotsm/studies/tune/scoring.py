"""A design's score over the scenarios: its objectives, its constraints and its success rate.

Per scenario the batch kernel gives the convergence time at [sweep] tolerance, the residual
band, the chattering index (total variation of u per second), the control energy and max|u|.
A scenario **succeeds** when it runs to the end, converges by the deadline (the constraint's,
else [sweep]'s, else the horizon) and stays within every limit of [tune.constraints]:
max|u| <= u_max and band <= b.

- Objectives take one statistic over the scenarios (mean, median, p90 or max); a scenario that
  does not converge counts with t_conv = T, the horizon.
- Constraints are values c with c <= 0 when met (optuna's convention): the success rate
  `p - rate`, and, for each limit L on a per-scenario metric m, `q_p(m) / L - 1` where q_p is
  the p-quantile over the scenarios (the value at least a share p of them stay below). The
  latter is necessary for the former and graded: it says how far an infeasible design is.
  Where the quantile is infinite (more scenarios than 1 - p stopped early or, for the
  deadline, never converged) the limit's value is not measured: optuna is given `CLIP`, and
  the score names the constraint in `unreached`, for reports to say so.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from fotsm.files.experiment_schema import TuneConstraints

#: The objectives a tune can minimise, and what they are.
OBJECTIVES = {
    "t_conv": "convergence time (s)",
    "chattering": "chattering: TV of u (1/s)",
    "energy": "control energy",
    "max_abs_u": "max |u|",
}
#: The per-scenario limits of [tune.constraints] and the metric each bounds.
LIMITS = {"max_abs_u": "max_abs_u", "residual_band": "residual_band", "deadline": "t_conv"}
#: A constraint's value is clipped here, so that a diverged scenario's inf ranks designs still.
CLIP = 1e3
STATISTICS: dict[str, Callable[[np.ndarray], Any]] = {
    "mean": np.mean,
    "median": np.median,
    "p90": lambda values: np.quantile(values, 0.9),
    "max": np.max,
}

#: Per-scenario columns: t_conv, residual_band, chattering, max_abs_u, energy (floats), ok (ran
#: to the end) and converged (by the deadline) as bools.
Scenarios = Mapping[str, np.ndarray]


@dataclass(frozen=True)
class Score:
    """What a design achieves over a set of scenarios."""

    objectives: dict[str, float]
    constraints: dict[str, float]
    success_rate: float
    missed: dict[str, float]
    unreached: tuple[str, ...] = ()

    @property
    def violation(self) -> float:
        """The sum of the constraints' excesses (0 when every constraint is met)."""
        return float(sum(max(value, 0.0) for value in self.constraints.values()))

    @property
    def feasible(self) -> bool:
        """Whether every constraint is met."""
        return self.violation == 0.0

    def as_dict(self) -> dict[str, object]:
        """Plain values, for optuna's user attributes and JSON."""
        return {
            "objectives": self.objectives,
            "constraints": self.constraints,
            "success_rate": self.success_rate,
            "missed": self.missed,
            "unreached": list(self.unreached),
        }

    @classmethod
    def from_dict(cls, record: Mapping[str, Any]) -> Score:
        """The score of `as_dict` (of this version or an earlier one, without `unreached`)."""
        return cls(
            dict(record["objectives"]),
            dict(record["constraints"]),
            float(record["success_rate"]),
            dict(record["missed"]),
            tuple(record.get("unreached", ())),
        )


def scenario_checks(scenarios: Scenarios, limits: TuneConstraints) -> dict[str, np.ndarray]:
    """Per scenario, whether it meets each requirement: 'convergence' (ran to the end and
    converged by the deadline), and each limit of [tune.constraints] given."""
    checks = {"convergence": np.asarray(scenarios["converged"], dtype=bool)}
    for name in ("max_abs_u", "residual_band"):
        limit = getattr(limits, name)
        if limit is not None:
            checks[name] = np.asarray(scenarios["ok"], dtype=bool) & (scenarios[LIMITS[name]] <= limit)
    return checks


def _quantile(values: np.ndarray, share: float) -> float:
    """The smallest value that a share `share` of the values do not exceed (inf stays inf)."""
    return float(np.quantile(np.nan_to_num(values, nan=np.inf, posinf=np.inf), share, method="inverted_cdf"))


def _relative_excess(value: float, limit: float) -> float:
    return float(min(value / limit - 1.0, CLIP))


def objective_values(scenarios: Scenarios, statistic: str, horizon: float) -> dict[str, float]:
    """Every objective's statistic over the scenarios (t_conv = horizon where not converged)."""
    reduce = STATISTICS[statistic]
    converged = np.asarray(scenarios["ok"], dtype=bool) & np.isfinite(scenarios["t_conv"])
    values = {"t_conv": np.where(converged, scenarios["t_conv"], horizon)}
    values.update(
        {name: np.nan_to_num(scenarios[name], nan=np.inf) for name in OBJECTIVES if name != "t_conv" and name in scenarios}
    )
    return {name: float(reduce(column)) for name, column in values.items()}


def score(scenarios: Scenarios, limits: TuneConstraints, statistic: str, horizon: float) -> Score:
    """The score of a design from its scenarios' metrics."""
    checks = scenario_checks(scenarios, limits)
    success = np.logical_and.reduce(list(checks.values()))
    rate = float(success.mean())
    share = limits.success_rate
    constraints = {"success_rate": share - rate}
    unreached = []
    for name, metric in LIMITS.items():
        limit = getattr(limits, name)
        if limit is not None:
            column = np.where(scenarios["ok"], scenarios[metric], np.inf)
            quantile = _quantile(column, share)
            constraints[name] = _relative_excess(quantile, limit)
            if not math.isfinite(quantile):
                unreached.append(name)
    missed = {name: float(1.0 - passed.mean()) for name, passed in checks.items()}
    return Score(objective_values(scenarios, statistic, horizon), constraints, rate, missed, tuple(unreached))

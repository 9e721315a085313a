"""Which trial becomes the tuned design.

- One objective (or several weighted into one): the feasible trial of least value.
- A Pareto front: among the feasible trials that no other feasible trial dominates, the one
  nearest the utopia point once each objective is scaled to [0, 1] over the front.
- No feasible trial: the least infeasible one (least total violation, then least value), which
  the tune reports with what it violates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from optuna.trial import FrozenTrial

from fotsm.studies.tune.scoring import Score

#: The user attributes of a told trial: its score (`Score.as_dict`) and its controller parameters.
SCORE = "score"
DESIGN = "design"


@dataclass(frozen=True)
class Choice:
    """The chosen trial, its score, and whether it meets every constraint."""

    trial: FrozenTrial
    score: Score

    @property
    def feasible(self) -> bool:
        """Whether the chosen design meets every constraint."""
        return self.score.feasible


def score_of(trial: FrozenTrial) -> Score:
    """A told trial's score."""
    return Score.from_dict(trial.user_attrs[SCORE])


def pareto_front(trials: list[FrozenTrial]) -> list[FrozenTrial]:
    """The trials that no other of `trials` dominates (every value <=, one <)."""
    values = np.array([t.values for t in trials])
    keep = [i for i in range(len(trials)) if not np.any(np.all(values <= values[i], axis=1) & np.any(values < values[i], axis=1))]
    return [trials[i] for i in keep]


def _knee(front: list[FrozenTrial]) -> FrozenTrial:
    values = np.array([t.values for t in front])
    low, high = values.min(axis=0), values.max(axis=0)
    scaled = (values - low) / np.where(high > low, high - low, 1.0)
    return front[int(np.argmin(np.linalg.norm(scaled, axis=1)))]


def choose(trials: list[FrozenTrial], pareto: bool) -> Choice:
    """The tuned design among the completed `trials` (at least one)."""
    feasible = [t for t in trials if score_of(t).feasible]
    if not feasible:
        least = min(trials, key=lambda t: (score_of(t).violation, t.values[0]))
        return Choice(least, score_of(least))
    best = _knee(pareto_front(feasible)) if pareto else min(feasible, key=lambda t: t.values[0])
    return Choice(best, score_of(best))

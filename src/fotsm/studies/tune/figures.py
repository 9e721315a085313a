"""The figures of a tune: the trials in the plane of t_conv and chattering coloured by max|u|
(with the feasible Pareto front), the optimisation history, and the free parameters'
importances (optuna's PED-ANOVA, which needs no further package)."""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
import optuna
from matplotlib.figure import Figure
from optuna.trial import FrozenTrial

from fotsm.studies.tune.scoring import OBJECTIVES, Score
from fotsm.studies.tune.selection import score_of

#: Fewer completed trials than this give no importances.
MIN_TRIALS_FOR_IMPORTANCE = 4


def _objective_matrix(trials: list[FrozenTrial], names: tuple[str, ...]) -> np.ndarray:
    return np.array([[score_of(t).objectives[name] for name in names] for t in trials]).reshape(len(trials), len(names))


def front_figure(trials: list[FrozenTrial], chosen: FrozenTrial, start: Score, title: str) -> Figure:
    """Every trial's t_conv against its chattering, coloured by max|u|; infeasible trials as
    grey crosses, the feasible front in (t_conv, chattering) joined, the start and the choice marked."""
    figure = Figure(figsize=(7.5, 5.0), layout="constrained")
    axis = figure.subplots()
    values = _objective_matrix(trials, ("t_conv", "chattering", "max_abs_u"))
    feasible = np.array([score_of(t).feasible for t in trials])
    if np.any(~feasible):
        axis.scatter(values[~feasible, 0], values[~feasible, 1], marker="x", color="0.7", s=18, label="infeasible")
    if np.any(feasible):
        points = axis.scatter(
            values[feasible, 0], values[feasible, 1], c=values[feasible, 2], cmap="viridis", s=22, label="feasible"
        )
        figure.colorbar(points, ax=axis, label=OBJECTIVES["max_abs_u"])
        kept = [t for t, ok in zip(trials, feasible, strict=True) if ok]
        front = _front_2d(kept)
        axis.plot(front[:, 0], front[:, 1], color="tab:red", linewidth=1, drawstyle="steps-post", label="feasible front")
    picked = score_of(chosen).objectives
    axis.scatter([start.objectives["t_conv"]], [start.objectives["chattering"]], marker="*", s=160, color="k", label="start")
    axis.scatter(
        [picked["t_conv"]],
        [picked["chattering"]],
        marker="o",
        s=110,
        facecolors="none",
        edgecolors="tab:red",
        linewidths=2,
        label="chosen",
    )
    axis.set_xlabel(OBJECTIVES["t_conv"])
    axis.set_ylabel(OBJECTIVES["chattering"])
    axis.set_yscale("log")
    axis.grid(True, alpha=0.3)
    axis.legend(loc="best", fontsize=8)
    axis.set_title(title)
    return figure


def _front_2d(trials: list[FrozenTrial]) -> np.ndarray:
    """The non-dominated points in (t_conv, chattering), sorted by t_conv."""
    values = _objective_matrix(trials, ("t_conv", "chattering"))
    order = np.argsort(values[:, 0])
    front, lowest = [], np.inf
    for point in values[order]:
        if point[1] < lowest:
            front.append(point)
            lowest = point[1]
    return np.array(front)


def history_figure(trials: list[FrozenTrial], targets: dict[str, Callable[[FrozenTrial], float]], title: str) -> Figure:
    """Each target (what optuna minimises) against the trial number: every trial, feasible or
    not, and the best feasible value so far."""
    figure = Figure(figsize=(7.5, 2.6 * len(targets) + 0.6), layout="constrained")
    axes = np.atleast_1d(figure.subplots(len(targets), 1, sharex=True))
    numbers = np.array([t.number for t in trials])
    feasible = np.array([score_of(t).feasible for t in trials])
    for axis, (label, target) in zip(axes, targets.items(), strict=True):
        values = np.array([target(t) for t in trials])
        axis.scatter(numbers[feasible], values[feasible], s=10, color="tab:blue", label="feasible")
        axis.scatter(numbers[~feasible], values[~feasible], s=10, marker="x", color="0.6", label="infeasible")
        best = np.minimum.accumulate(np.where(feasible, values, np.inf))
        shown = np.isfinite(best)
        axis.plot(numbers[shown], best[shown], color="tab:red", drawstyle="steps-post", label="best feasible so far")
        axis.set_ylabel(label)
        axis.grid(True, alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[0].set_title(title)
    axes[-1].set_xlabel("trial")
    return figure


def importances(study: optuna.Study, target: Callable[[FrozenTrial], float]) -> dict[str, float]:
    """The free parameters' importances for `target` (PED-ANOVA), {} with too few trials."""
    trials = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    if len(trials) < MIN_TRIALS_FOR_IMPORTANCE:
        return {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        evaluator = optuna.importance.PedAnovaImportanceEvaluator()
        try:
            return optuna.importance.get_param_importances(study, evaluator=evaluator, target=target)
        except (ValueError, RuntimeError, ZeroDivisionError):
            return {}


def importance_figure(found: dict[str, dict[str, float]], title: str) -> Figure:
    """Bars of each target's parameter importances."""
    figure = Figure(
        figsize=(7.5, 1.0 + 0.45 * max(1, max((len(v) for v in found.values()), default=1)) * max(1, len(found))),
        layout="constrained",
    )
    axes = np.atleast_1d(figure.subplots(max(1, len(found)), 1))
    for axis, (label, values) in zip(axes, found.items(), strict=False):
        names = list(values)[::-1]
        axis.barh(names, [values[n] for n in names], color="tab:blue")
        axis.set_xlabel(f"importance for {label}")
        axis.grid(True, axis="x", alpha=0.3)
    if not any(found.values()):
        axes[0].text(0.5, 0.5, "too few completed trials for importances", ha="center", va="center", transform=axes[0].transAxes)
    axes[0].set_title(title)
    return figure

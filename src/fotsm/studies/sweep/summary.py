"""What a sweep found: counts and percentiles, the histogram of convergence times, the success
rate over one or two swept parameters (a heat map), and the worst trajectories, each written
as an experiment file of its own so that `fotsm run` reruns it alone.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from fotsm import _io
from fotsm._io import finite_or_none
from fotsm.files.experiment_file import config_document, config_toml
from fotsm.kernels.status import Status
from fotsm.studies.sweep.study import Study

HISTOGRAM = "convergence_times.png"
HEATMAP = "success_rate.png"
SUMMARY = "summary.json"
WORST = "worst"
MAX_LEVELS = 25
BINS = 16


def _levels(values: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """Each value's cell on an axis, and the cells' labels: the distinct values of a grid (up
    to MAX_LEVELS), else BINS equal bins over the range."""
    distinct = np.unique(values)
    if distinct.size <= MAX_LEVELS:
        return np.searchsorted(distinct, values), [f"{v:.3g}" for v in distinct]
    edges = np.linspace(distinct[0], distinct[-1], BINS + 1)
    cells = np.clip(np.digitize(values, edges) - 1, 0, BINS - 1)
    return cells, [f"{0.5 * (a + b):.3g}" for a, b in zip(edges[:-1], edges[1:], strict=True)]


def _thin_ticks(axis: Any, which: str, labels: list[str]) -> None:
    """Cell-centred ticks, at most eight of them."""
    positions = np.arange(0, len(labels), max(1, math.ceil(len(labels) / 8)))
    getattr(axis, f"set_{which}ticks")(positions + 0.5, [labels[i] for i in positions])


def success_figure(table: Mapping[str, np.ndarray], columns: list[str], title: str) -> Figure:
    """The share of converged trajectories over one column (a curve) or two (a heat map)."""
    success = table["converged"].astype(float)
    figure = Figure(figsize=(7.0, 5.0), layout="constrained")
    axis = figure.subplots()
    if len(columns) == 1:
        cells, labels = _levels(table[columns[0]])
        rates = [success[cells == c].mean() if np.any(cells == c) else np.nan for c in range(len(labels))]
        axis.plot(np.arange(len(labels)) + 0.5, rates, marker="o")
        _thin_ticks(axis, "x", labels)
        axis.set_xlabel(columns[0])
        axis.set_ylabel("success rate")
        axis.set_ylim(-0.02, 1.02)
        axis.grid(True, alpha=0.3)
    else:
        (x_cells, x_labels), (y_cells, y_labels) = _levels(table[columns[0]]), _levels(table[columns[1]])
        total = np.zeros((len(y_labels), len(x_labels)))
        hits = np.zeros_like(total)
        np.add.at(total, (y_cells, x_cells), 1.0)
        np.add.at(hits, (y_cells, x_cells), success)
        with np.errstate(invalid="ignore", divide="ignore"):
            rate = np.where(total > 0, hits / total, np.nan)
        mesh = axis.pcolormesh(rate, vmin=0.0, vmax=1.0, cmap="viridis")
        figure.colorbar(mesh, ax=axis, label="success rate")
        _thin_ticks(axis, "x", x_labels)
        _thin_ticks(axis, "y", y_labels)
        axis.set_xlabel(columns[0])
        axis.set_ylabel(columns[1])
        if rate.size <= 100:
            for (i, j), value in np.ndenumerate(rate):
                if np.isfinite(value):
                    axis.text(j + 0.5, i + 0.5, f"{value:.2f}", ha="center", va="center", color="w" if value < 0.5 else "k", fontsize=8)
    axis.set_title(title)
    return figure


def histogram_figure(t_conv: np.ndarray, converged: np.ndarray, deadline: float | None, title: str) -> Figure:
    """The histogram of the convergence times of the converged trajectories."""
    figure = Figure(figsize=(7.0, 4.0), layout="constrained")
    axis = figure.subplots()
    times = t_conv[converged]
    if times.size:
        axis.hist(times, bins=min(40, max(5, int(np.sqrt(times.size)))), color="tab:blue", alpha=0.85)
    else:
        axis.text(0.5, 0.5, "no trajectory converged", ha="center", va="center", transform=axis.transAxes)
    if deadline is not None:
        axis.axvline(deadline, color="tab:red", linestyle="--", label=f"deadline {deadline:g} s")
        axis.legend(loc="upper right")
    axis.set_xlabel("convergence time (s)")
    axis.set_ylabel("trajectories")
    axis.set_title(title)
    axis.grid(True, alpha=0.3)
    return figure


def _worst(table: Mapping[str, np.ndarray], count: int) -> list[int]:
    """The rows of the worst simulated trajectories: diverged, stopped, not converged, then
    the slowest, then the widest residual band (invalid parameters are not simulated)."""
    outcome = table["outcome"]
    rank = np.where(table["diverged"], 0, np.where(outcome != Status.OK.outcome, 1, np.where(table["converged"], 3, 2)))
    slowest = -np.nan_to_num(table["t_conv"], posinf=1e300)
    widest = -np.nan_to_num(table["residual_band"], posinf=1e300)
    order = np.lexsort((widest, slowest, rank))
    return [int(i) for i in order[outcome[order] != Status.INVALID_PARAMETERS.outcome][:count]]


def _set(document: dict[str, Any], path: str, value: Any) -> None:
    *tables, key = path.split(".")
    for name in tables:
        document = document.setdefault(name, {})
    document[key] = value


def worst_case_document(study: Study, name: str, trajectory: int, row: Mapping[str, Any]) -> dict[str, Any]:
    """The experiment file of one trajectory: the swept file with that trajectory's values."""
    document = config_document(study.config)
    for parameter in study.parameters:
        _set(document, parameter.path, parameter.plain(np.array([row[c] for c in parameter.columns])))
    document["name"] = f"{name}, trajectory {trajectory}"
    document["description"] = f"trajectory {trajectory} of the sweep of {name} (seed {study.spec.seed}), rerun alone"
    return document


def _stats(values: np.ndarray) -> dict[str, float | None] | None:
    if values.size == 0:
        return None
    quantiles = np.percentile(values, [50, 90, 99])
    return {
        "median": finite_or_none(quantiles[0]), "p90": finite_or_none(quantiles[1]),
        "p99": finite_or_none(quantiles[2]), "max": finite_or_none(float(np.max(values))),
    }


def heatmap_columns(study: Study) -> list[str]:
    """The columns the success figure shows: [sweep] heatmap, else the first two swept ones."""
    return list(study.spec.heatmap) if study.spec.heatmap else list(study.columns[:2])


def summarize_sweep(study: Study, table: Mapping[str, np.ndarray], folder: Path, name: str) -> dict[str, Any]:
    """Write the figures, the worst cases and summary.json into `folder`; the summary."""
    converged, outcome = table["converged"], table["outcome"]
    total = int(converged.size)
    invalid = int(np.sum(outcome == Status.INVALID_PARAMETERS.outcome))
    within = f"within {study.spec.tolerance:g}" + (f" by {study.spec.deadline:g} s" if study.spec.deadline else "")
    title = f"{name}: {int(converged.sum())} of {total} converged {within}"
    _io.save_figure(histogram_figure(table["t_conv"], converged, study.spec.deadline, title), folder / HISTOGRAM, dpi=110)
    _io.save_figure(success_figure(table, heatmap_columns(study), title), folder / HEATMAP, dpi=110)
    worst = []
    for row_index in _worst(table, study.spec.worst_cases):
        trajectory = int(table["trajectory"][row_index])
        row = {column: values[row_index] for column, values in table.items()}
        file = f"{WORST}/trajectory-{trajectory:06d}.toml"
        _io.write_text(folder / file, config_toml(worst_case_document(study, name, trajectory, row)))
        worst.append({
            "trajectory": trajectory, "outcome": str(outcome[row_index]), "converged": bool(converged[row_index]),
            "t_conv": finite_or_none(row["t_conv"]), "residual_band": finite_or_none(row["residual_band"]),
            "parameters": {column: float(row[column]) for column in study.columns}, "file": file,
        })
    summary = {
        "name": name,
        "trajectories": total,
        "seed": study.spec.seed,
        "tolerance": study.spec.tolerance,
        "deadline": study.spec.deadline,
        "converged": int(converged.sum()),
        "success_rate": float(converged.mean()) if total else math.nan,
        "diverged": int(table["diverged"].sum()),
        "stopped_early": int(np.sum((outcome != Status.OK.outcome) & (outcome != Status.INVALID_PARAMETERS.outcome))),
        "invalid_parameters": invalid,
        "t_conv": _stats(table["t_conv"][converged]),
        "residual_band": _stats(table["residual_band"][converged]),
        "chattering": _stats(table["chattering"][outcome == Status.OK.outcome]),
        "max_abs_u": _stats(table["max_abs_u"][outcome == Status.OK.outcome]),
        "worst_cases": worst,
        "files": {"results": "results.csv", "histogram": HISTOGRAM, "success_rate": HEATMAP, "manifest": "manifest.json"},
    }
    _io.write_text(folder / SUMMARY, json.dumps(summary, indent=2) + "\n")
    return summary


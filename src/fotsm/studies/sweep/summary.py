"""What a sweep found: counts and percentiles, the histogram of convergence times, the success
rate over one or two swept parameters (a heat map), and the worst trajectories, each written
as an experiment file of its own so that `fotsm run` reruns it alone.

All of it is counted from the chunk files a chunk at a time (`tallies`), exactly, in memory
that does not grow with the number of trajectories.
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
from fotsm.files.experiment_schema import Grid
from fotsm.studies.sweep.store import (
    CHUNKS,
    MANIFEST,
    RESULTS,
    ResultStore,
)
from fotsm.studies.sweep.study import Study
from fotsm.studies.sweep.tallies import (
    ConvergenceHistogram,
    Counts,
    Statistic,
    SuccessCells,
    WorstRows,
    gather,
)

HISTOGRAM = "convergence_times.png"
HEATMAP = "success_rate.png"
SUMMARY = "summary.json"
WORST = "worst"


def _thin_ticks(axis: Any, which: str, labels: list[str]) -> None:
    """Cell-centred ticks, at most eight of them."""
    positions = np.arange(0, len(labels), max(1, math.ceil(len(labels) / 8)))
    getattr(axis, f"set_{which}ticks")(positions + 0.5, [labels[i] for i in positions])


def success_figure(cells: SuccessCells, title: str) -> Figure:
    """The share of converged trajectories over one column (a curve) or two (a heat map)."""
    figure = Figure(figsize=(7.0, 5.0), layout="constrained")
    axis = figure.subplots()
    rate = cells.rate
    if len(cells.axes) == 1:
        (only,) = cells.axes
        axis.plot(np.arange(rate.size) + 0.5, rate, marker="o")
        _thin_ticks(axis, "x", only.labels)
        axis.set_xlabel(only.column)
        axis.set_ylabel("success rate")
        axis.set_ylim(-0.02, 1.02)
        axis.grid(True, alpha=0.3)
    else:
        across, up = cells.axes
        mesh = axis.pcolormesh(rate, vmin=0.0, vmax=1.0, cmap="viridis")
        figure.colorbar(mesh, ax=axis, label="success rate")
        _thin_ticks(axis, "x", across.labels)
        _thin_ticks(axis, "y", up.labels)
        axis.set_xlabel(across.column)
        axis.set_ylabel(up.column)
        if rate.size <= 100:
            for (i, j), value in np.ndenumerate(rate):
                if np.isfinite(value):
                    axis.text(
                        j + 0.5, i + 0.5, f"{value:.2f}", ha="center", va="center", color="w" if value < 0.5 else "k", fontsize=8
                    )
    axis.set_title(title)
    return figure


def histogram_figure(histogram: ConvergenceHistogram, deadline: float | None, title: str) -> Figure:
    """The histogram of the convergence times of the converged trajectories."""
    figure = Figure(figsize=(7.0, 4.0), layout="constrained")
    axis = figure.subplots()
    if histogram.n:
        axis.hist(histogram.edges[:-1], bins=histogram.edges.tolist(), weights=histogram.counts, color="tab:blue", alpha=0.85)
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


def _stats(statistic: Statistic) -> dict[str, float | None] | None:
    values = statistic.values
    return None if values is None else {key: finite_or_none(value) for key, value in values.items()}


def converged_within(tolerance: float, deadline: float | None) -> str:
    """What "converged" means in a sweep's counts and its `converged` column: within the
    tolerance for good from a time no later than the deadline (without one: the end of the run)."""
    by = f"the deadline t = {deadline:g} s" if deadline else "the end of the run"
    return f"within {tolerance:g} by {by}"


def heatmap_columns(study: Study) -> list[str]:
    """The columns the success figure shows: [sweep] heatmap; else the first two columns of the
    parameters swept over a grid (the values the study compares: a curve over one, a heat
    map over two); the first two swept columns when none is gridded."""
    if study.spec.heatmap:
        return list(study.spec.heatmap)
    gridded = [column for p in study.parameters if isinstance(p.distribution, Grid) for column in p.columns]
    return (gridded or list(study.columns))[:2]


def summarize_sweep(study: Study, store: ResultStore, name: str, csv: Path | None = None) -> dict[str, Any]:
    """Count the rows of a complete `store` (a chunk at a time), write the figures, the worst
    cases and summary.json into its folder; the summary. `csv` is the CSV export, if any."""
    folder, spec = store.folder, study.spec
    counts, histogram, cells = Counts(), ConvergenceHistogram(), SuccessCells(heatmap_columns(study))
    worst_rows = WorstRows(spec.worst_cases, study.columns)
    statistics = {
        "t_conv": Statistic("t_conv", "converged"),
        "residual_band": Statistic("residual_band", "converged"),
        "chattering": Statistic("chattering", "ok"),
        "max_abs_u": Statistic("max_abs_u", "ok"),
    }
    gather(store.chunks, [counts, histogram, cells, worst_rows, *statistics.values()])
    title = f"{name}: {counts.converged} of {counts.total} converged {converged_within(spec.tolerance, spec.deadline)}"
    _io.save_figure(histogram_figure(histogram, spec.deadline, title), folder / HISTOGRAM, dpi=110)
    _io.save_figure(success_figure(cells, title), folder / HEATMAP, dpi=110)
    worst = []
    for row in worst_rows.worst():
        trajectory = int(row["trajectory"])
        file = f"{WORST}/trajectory-{trajectory:06d}.toml"
        _io.write_text(folder / file, config_toml(worst_case_document(study, name, trajectory, row)))
        worst.append(
            {
                "trajectory": trajectory,
                "outcome": str(row["outcome"]),
                "converged": bool(row["converged"]),
                "t_conv": finite_or_none(row["t_conv"]),
                "residual_band": finite_or_none(row["residual_band"]),
                "parameters": {column: float(row[column]) for column in study.columns},
                "file": file,
            }
        )
    files = {"chunks": f"{CHUNKS}/", "histogram": HISTOGRAM, "success_rate": HEATMAP, "manifest": MANIFEST}
    if csv is not None:
        files["results"] = RESULTS
    summary = {
        "name": name,
        "trajectories": counts.total,
        "seed": spec.seed,
        "tolerance": spec.tolerance,
        "deadline": spec.deadline,
        "converged": counts.converged,
        "converged_means": converged_within(spec.tolerance, spec.deadline),
        "success_rate": counts.converged / counts.total if counts.total else math.nan,
        "diverged": counts.diverged,
        "stopped_early": counts.stopped_early,
        "invalid_parameters": counts.invalid,
        **{key: _stats(statistic) for key, statistic in statistics.items()},
        "worst_cases": worst,
        "files": files,
    }
    _io.write_text(folder / SUMMARY, json.dumps(summary, indent=2) + "\n")
    return summary

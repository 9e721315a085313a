"""Figures of a run: the states (with their convergence on a log scale) and the control.

Figures are built with matplotlib's object API (no pyplot state), so they work in scripts,
notebooks and the CLI alike.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from fotsm.metrics.convergence import convergence_time
from fotsm.simulation.result import SimulationResult


def states_figure(result: SimulationResult, title: str, tols: Sequence[float] = (1e-2, 1e-3)) -> Figure:
    """The states against time, and max|x_i| on a log scale with the convergence times."""
    figure = Figure(figsize=(7.5, 5.6), layout="constrained")
    top, bottom = figure.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    for i, name in enumerate(result.state_names):
        top.plot(result.t, result.x[:, i], label=name, linewidth=1.4)
    top.axhline(0.0, color="0.6", linewidth=0.6)
    top.set_ylabel("state")
    top.set_title(title)
    top.legend(loc="upper right")
    magnitude = np.max(np.abs(result.x), axis=1)
    bottom.semilogy(result.t, np.maximum(magnitude, 1e-16), color="k", linewidth=1.0, label=r"$\max_i |x_i|$")
    for tol, style in zip(tols, ("--", ":"), strict=False):
        bottom.axhline(tol, color="tab:red", linestyle=style, linewidth=0.8)
        crossing = convergence_time(result.t, result.x, tol)
        if np.isfinite(crossing):
            bottom.axvline(crossing, color="tab:red", linestyle=style, linewidth=0.8, label=f"tol {tol:g}: {crossing:.3f} s")
    bottom.set_ylim(max(1e-12, float(np.min(magnitude[magnitude > 0])) / 3 if np.any(magnitude > 0) else 1e-12), None)
    bottom.set_xlabel("time (s)")
    bottom.set_ylabel(r"$\max_i |x_i|$")
    bottom.legend(loc="upper right", fontsize="small")
    for axis in (top, bottom):
        axis.grid(True, alpha=0.3)
    return figure


def control_figure(result: SimulationResult, title: str, reference_range: tuple[float, float] | None = None) -> Figure:
    """The control against time; `reference_range` (e.g. a paper figure's axis) as dashed lines."""
    figure = Figure(figsize=(7.5, 3.8), layout="constrained")
    axis = figure.subplots()
    inputs = result.inputs
    for i, name in enumerate(result.input_names):
        axis.plot(result.t, inputs[:, i], linewidth=1.2, label=name)
    if reference_range is not None:
        for level in reference_range:
            axis.axhline(level, color="0.5", linestyle="--", linewidth=0.8)
        axis.plot([], [], color="0.5", linestyle="--", linewidth=0.8, label="paper's figure axis")
    axis.set_xlabel("time (s)")
    axis.set_ylabel("control input")
    axis.set_title(title)
    axis.grid(True, alpha=0.3)
    axis.legend(loc="upper right")
    return figure

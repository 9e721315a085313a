"""Overlay figures of several runs on one plant: the states, the control and the sliding variable.

Each run keeps its colour across the figures, and the first runs are drawn on top. The control
gets one row per run (a switching law would hide every other), with a zoom of 50 ms in the
sliding phase where switching shows sample by sample; the sliding variable is drawn as |s| on a
log scale (each controller's own s).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from fotsm.simulation.figures import series_style
from fotsm.simulation.result import SimulationResult

Run = tuple[str, SimulationResult]
ZOOM_START = 5.0
ZOOM_LENGTH = 0.05
FLOOR = 1e-12


def _legend(figure: Figure, axis: Axes) -> None:
    handles, labels = axis.get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside right upper", fontsize="small")


def states_overlay(runs: Sequence[Run], title: str) -> Figure:
    """Each state of every run, and max_i |x_i| on a log scale."""
    n = runs[0][1].x.shape[1]
    figure = Figure(figsize=(10.0, 2.1 * (n + 1) + 0.6), layout="constrained")
    axes = figure.subplots(n + 1, 1, sharex=True)
    for index, (label, result) in enumerate(runs):
        on_top, style = len(runs) - index, series_style(index)
        for i in range(n):
            axes[i].plot(result.t, result.x[:, i], **style, linewidth=1.0, label=label, zorder=on_top)
        magnitude = np.maximum(np.max(np.abs(result.x), axis=1), FLOOR)
        axes[n].semilogy(result.t, magnitude, **style, linewidth=0.8, zorder=on_top, rasterized=True)
    for i, name in enumerate(runs[0][1].state_names):
        axes[i].set_ylabel(name)
    axes[n].set_ylabel(r"$\max_i |x_i|$")
    axes[n].set_ylim(1e-7, 10.0)
    axes[n].set_xlabel("time (s)")
    axes[0].set_title(f"{title}: states")
    for axis in axes:
        axis.grid(True, alpha=0.3)
    _legend(figure, axes[0])
    return figure


def control_panels(runs: Sequence[Run], title: str) -> Figure:
    """u of each run in a row of its own: over the horizon, and over 50 ms of the sliding phase."""
    figure = Figure(figsize=(10.0, 1.05 * len(runs) + 0.9), layout="constrained")
    axes = figure.subplots(len(runs), 2, sharex="col", squeeze=False, width_ratios=(3, 1))
    for row, (label, result) in enumerate(runs):
        whole, zoom = axes[row]
        colour = series_style(row)["color"]  # a row of its own: the colour names it
        whole.plot(result.t, result.u, color=colour, linewidth=0.7, rasterized=True)
        window = (result.t >= ZOOM_START) & (result.t <= ZOOM_START + ZOOM_LENGTH)
        zoom.step(result.t[window], result.u[window], where="post", color=colour, linewidth=0.8)
        whole.set_ylabel(label, rotation=0, ha="right", va="center", fontsize="small")
        for axis in (whole, zoom):
            axis.grid(True, alpha=0.3)
            axis.tick_params(labelsize="x-small")
    axes[0, 0].set_title(f"{title}: control u")
    axes[0, 1].set_title(f"{ZOOM_START:g} to {ZOOM_START + ZOOM_LENGTH:g} s, samples held", fontsize="small")
    axes[-1, 0].set_xlabel("time (s)")
    axes[-1, 1].set_xlabel("time (s)")
    return figure


def sliding_overlay(runs: Sequence[Run], title: str) -> Figure:
    """|s| of every run on a log scale."""
    figure = Figure(figsize=(10.0, 4.0), layout="constrained")
    axis = figure.subplots()
    for index, (label, result) in enumerate(runs):
        magnitude = np.maximum(np.abs(result.s), FLOOR)
        style = series_style(index)
        axis.semilogy(result.t, magnitude, **style, linewidth=0.8, label=label, zorder=len(runs) - index, rasterized=True)
    axis.set_ylim(1e-9, None)
    axis.set_title(f"{title}: |s| (each controller's own sliding variable)")
    axis.set_xlabel("time (s)")
    axis.set_ylabel("|s|")
    axis.grid(True, alpha=0.3)
    _legend(figure, axis)
    return figure


def overlay_figures(runs: Sequence[Run], title: str) -> dict[str, Figure]:
    """The three overlays by the suffix of their file name."""
    return {
        "states": states_overlay(runs, title),
        "control": control_panels(runs, title),
        "sliding": sliding_overlay(runs, title),
    }

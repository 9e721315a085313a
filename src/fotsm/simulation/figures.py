"""Figures of a run: the states (a tracking run's angle errors) with their convergence on a log
scale, the sliding variable s, and the control (the law's command beside what the plant
received, and the actuator's limits, when an actuator model is on).

Figures are built with matplotlib's object API (no pyplot state), so they work in scripts,
notebooks and the CLI alike; each panel is drawn by one function that the figures share.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure

from fotsm.metrics.convergence import convergence_time
from fotsm.simulation.result import SimulationResult

#: The line styles that tell series apart once the ten colours of tab10 are used up.
LINE_STYLES = ("-", "--", "-.", ":")

#: The logged sliding variables: s, or s1..sm for m inputs.
SLIDING_NAME = re.compile(r"s\d*")
COMMAND_SUFFIX = "_command"


def series_style(index: int) -> dict[str, Any]:
    """The colour and line style of the `index`-th series of a figure: tab10's colours, then
    the same colours dashed, ..., so that no two of up to 40 series look alike."""
    return {"color": colormaps["tab10"](index % 10), "linestyle": LINE_STYLES[index // 10 % len(LINE_STYLES)]}


def measured(result: SimulationResult) -> tuple[np.ndarray, tuple[str, ...], str]:
    """What a run is measured by: its states, or a tracking run's angle errors; their names
    and the symbol of their magnitude (x or e)."""
    if result.tracking:
        return result.errors, tuple(f"e_{name}" for name in result.state_names[: result.errors.shape[1]]), "e"
    return result.x, result.state_names, "x"


def sliding_names(result: SimulationResult) -> tuple[str, ...]:
    """The logged sliding variables of the run (none for a law that logs none)."""
    return tuple(name for name in result.log_names if SLIDING_NAME.fullmatch(name))


def _draw_signals(axis: Any, result: SimulationResult) -> None:
    values, names, symbol = measured(result)
    for i, name in enumerate(names):
        axis.plot(result.t, values[:, i], label=name, linewidth=1.4)
    axis.axhline(0.0, color="0.6", linewidth=0.6)
    axis.set_ylabel("angle error (rad)" if symbol == "e" else "state")
    axis.legend(loc="upper right")


def _draw_magnitude(axis: Any, result: SimulationResult, tols: Sequence[float]) -> None:
    values, _, symbol = measured(result)
    magnitude = np.max(np.abs(values), axis=1)
    label = rf"$\max_i |{symbol}_i|$"
    axis.semilogy(result.t, np.maximum(magnitude, 1e-16), color="k", linewidth=1.0, label=label)
    for tol, style in zip(tols, ("--", ":"), strict=False):
        axis.axhline(tol, color="tab:red", linestyle=style, linewidth=0.8)
        crossing = convergence_time(result.t, values, tol)
        if np.isfinite(crossing):
            axis.axvline(crossing, color="tab:red", linestyle=style, linewidth=0.8, label=f"tol {tol:g}: {crossing:.3f} s")
    positive = magnitude[magnitude > 0]
    axis.set_ylim(max(1e-12, float(np.min(positive)) / 3) if positive.size else 1e-12, None)
    axis.set_ylabel(label)
    axis.legend(loc="upper right", fontsize="small")


def _draw_sliding(axis: Any, result: SimulationResult, log_scale: bool) -> None:
    names = sliding_names(result)
    for name in names:
        s = result.signal(name)
        if log_scale:
            axis.semilogy(result.t, np.maximum(np.abs(s), 1e-16), linewidth=1.0, label=f"|{name}|")
        else:
            axis.plot(result.t, s, linewidth=1.2, label=name)
    if not names:
        axis.text(0.5, 0.5, "the controller logs no sliding variable", ha="center", va="center", transform=axis.transAxes)
        return
    if not log_scale:
        axis.axhline(0.0, color="0.6", linewidth=0.6)
    axis.set_ylabel("|s|" if log_scale else "sliding variable s")
    axis.legend(loc="upper right", fontsize="small")


def _draw_control(axis: Any, result: SimulationResult, reference_range: tuple[float, float] | None = None) -> None:
    inputs = result.inputs
    commanded = [f"{name}{COMMAND_SUFFIX}" in result.log_names for name in result.input_names]
    for i, name in enumerate(result.input_names):
        (line,) = axis.plot(result.t, inputs[:, i], linewidth=1.2, label=f"{name} applied" if commanded[i] else name)
        if commanded[i]:
            command = result.signal(f"{name}{COMMAND_SUFFIX}")
            axis.plot(
                result.t, command, linewidth=0.9, linestyle="--", color=line.get_color(), alpha=0.8, label=f"{name} commanded"
            )
    if result.input_limits is not None:
        _draw_limits(axis, result.input_limits, len(result.input_names))
    if reference_range is not None:
        for level in reference_range:
            axis.axhline(level, color="0.5", linestyle="--", linewidth=0.8)
        axis.plot([], [], color="0.5", linestyle="--", linewidth=0.8, label="paper's figure axis")
    axis.set_ylabel("control input")
    axis.legend(loc="upper right", fontsize="small")


def _draw_limits(axis: Any, limits: np.ndarray, n_inputs: int) -> None:
    """The actuator's saturation: one pair of lines if every input shares it, else one per input."""
    shared = bool(np.all(limits == limits[:, :1]))
    for j in range(1 if shared else n_inputs):
        label = "actuator limits" if shared else f"limits of input {j + 1}"
        for row, level in enumerate(limits[:, j]):
            if np.isfinite(level):
                axis.axhline(
                    level,
                    color="tab:red" if shared else f"C{j}",
                    linestyle="-.",
                    linewidth=0.9,
                    label=label if row == 0 else None,
                )


def _finish(figure: Figure, axes: Sequence[Any], title: str) -> Figure:
    axes[0].set_title(title)
    axes[-1].set_xlabel("time (s)")
    for axis in axes:
        axis.grid(True, alpha=0.3)
    return figure


def states_figure(result: SimulationResult, title: str, tols: Sequence[float] = (1e-2, 1e-3)) -> Figure:
    """The states (a tracking run's angle errors e_i = q_i - q_d,i) against time, and their
    largest magnitude on a log scale with the convergence times."""
    figure = Figure(figsize=(7.5, 5.6), layout="constrained")
    top, bottom = figure.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    _draw_signals(top, result)
    _draw_magnitude(bottom, result, tols)
    return _finish(figure, (top, bottom), title)


def sliding_figure(result: SimulationResult, title: str) -> Figure:
    """The sliding variable s (Eq. 2) against time, and |s| on a log scale."""
    figure = Figure(figsize=(7.5, 5.0), layout="constrained")
    top, bottom = figure.subplots(2, 1, sharex=True)
    _draw_sliding(top, result, log_scale=False)
    _draw_sliding(bottom, result, log_scale=True)
    return _finish(figure, (top, bottom), title)


def control_figure(result: SimulationResult, title: str, reference_range: tuple[float, float] | None = None) -> Figure:
    """The control against time: what the plant received, the law's command beside it and the
    actuator's limits when an actuator model is on; `reference_range` (e.g. a paper figure's
    axis) as dashed lines."""
    figure = Figure(figsize=(7.5, 3.8), layout="constrained")
    axis = figure.subplots()
    _draw_control(axis, result, reference_range)
    return _finish(figure, (axis,), title)


def run_figure(result: SimulationResult, title: str, tols: Sequence[float] = (1e-2, 1e-3)) -> Figure:
    """One figure of a run (`SimulationResult.plot`): the states or errors, their magnitude and
    |s| on log scales, and the control."""
    figure = Figure(figsize=(7.5, 9.0), layout="constrained")
    axes = figure.subplots(4, 1, sharex=True, height_ratios=(3, 2, 2, 2.5))
    _draw_signals(axes[0], result)
    _draw_magnitude(axes[1], result, tols)
    _draw_sliding(axes[2], result, log_scale=True)
    _draw_control(axes[3], result)
    return _finish(figure, axes, title)

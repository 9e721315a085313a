"""`fotsm compare --disturbance-sweep`: how each controller of a comparison copes with
disturbances d = A sin(omega t) beyond the paper's 0.1 sin(20 t).

Every controller keeps its matched design for the paper's disturbance (`compare.design.matched_design`):
the sweep asks what a fixed design survives, not what a redesign could do. A run converges
when it does not stop and max_i |x_i| stays below `tol` over the last 20% of the horizon (its
residual band). For each design the table sets the outcome against the disturbances its theory
tolerates at its gain (`DisturbanceLimit`).

For the model-based law the network is meant to learn rho_1 = d' (Eq. 4); its input
y = [x, x_n'] holds no time, so once x rests near 0 the network sees a constant y and can only
output a constant. The sweep measures the share of d' it explains over the last 20% of the run,
1 - RMS(W^T phi - d') / RMS(d'): near 0 means the switching gain alone rejects d'. A probe row
runs the same law with adaptation 10^4 times faster (gamma1 / 10^4): the network can then follow
d' in time, as a fast adaptive loop on s, though not as a function of y.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from fotsm import _io
from fotsm._io import finite_or_none
from fotsm._validation import positive
from fotsm.catalog.controllers import build_controller
from fotsm.catalog.paper import DEFAULT_TS, HORIZON, INITIAL_STATES
from fotsm.errors import ConfigurationError
from fotsm.metrics.convergence import residual_band
from fotsm.simulation.result import SimulationResult
from fotsm.studies.compare.design import (
    PAPER_PLANT,
    Contender,
    comparison_plant,
    matched_design,
)
from fotsm.studies.compare.report import needs_text, output_stem
from fotsm.studies.compare.run import run_controller
from fotsm.systems.sinusoidal import SinusoidallyDisturbedChain

DEFAULT_AMPLITUDES = (0.03, 0.1, 0.3, 1.0, 3.0)
DEFAULT_FREQUENCIES = (1.0, 5.0, 20.0, 50.0, 200.0)
#: The paper's sample period: at 1e-3 the sampling band of a sgn law with K = 50 alone exceeds 1e-2.
SWEEP_TS = DEFAULT_TS
SWEEP_TOL = 1e-2
TAIL = 0.2
#: The adaptation probe divides the paper's gamma1 by this.
FAST_ADAPTATION = 1e4


@dataclass(frozen=True)
class SweepPoint:
    """One controller under one disturbance."""

    amplitude: float
    frequency: float
    converged: bool
    residual_band: float
    admitted: bool
    failure: str | None
    network_share: float | None

    def as_json(self) -> dict[str, Any]:
        """The point's record; a stopped run has no band (null)."""
        return {
            "amplitude": self.amplitude,
            "frequency": self.frequency,
            "converged": self.converged,
            "residual_band": finite_or_none(self.residual_band),
            "within_theory_bound": self.admitted,
            "network_share_of_d_rate": finite_or_none(self.network_share),
            "failure": self.failure,
        }


@dataclass(frozen=True)
class SweepRow:
    """One controller over the grid."""

    contender: Contender
    points: list[SweepPoint]

    def count(self, admitted: bool) -> tuple[int, int]:
        """(converged, all) among the points inside (or outside) the theory's bound."""
        chosen = [p for p in self.points if p.admitted == admitted]
        return sum(p.converged for p in chosen), len(chosen)

    def bands(self, admitted: bool) -> np.ndarray:
        """The residual bands inside (or outside) the theory's bound; inf where the run stopped."""
        return np.array([p.residual_band for p in self.points if p.admitted == admitted])


@dataclass(frozen=True)
class DisturbanceSweep:
    """Every controller of a case's comparison over a grid of disturbances."""

    case: int
    plant_name: str
    Ts: float
    T: float
    tol: float
    amplitudes: tuple[float, ...]
    frequencies: tuple[float, ...]
    rule: tuple[str, ...]
    rows: list[SweepRow] = field(default_factory=list)

    @property
    def stem(self) -> str:
        """The file name stem of the sweep's outputs."""
        return output_stem("sweep", self.case, self.plant_name)

    def as_json(self) -> dict[str, Any]:
        """`{"case": N, "sweep": {...}, "controllers": [{"name", "needs", "points"}, ...]}`."""
        return {
            "case": self.case,
            "plant": self.plant_name,
            "sweep": {
                "amplitudes": list(self.amplitudes),
                "frequencies_rad_s": list(self.frequencies),
                "Ts": self.Ts,
                "T": self.T,
                "tol": self.tol,
            },
            "gain_rule": list(self.rule),
            "controllers": [
                {
                    "name": row.contender.label,
                    "needs": list(row.contender.needs),
                    "theory_bound": row.contender.limit.text,
                    "points": [p.as_json() for p in row.points],
                }
                for row in self.rows
            ],
        }


def grid_values(name: str, values: Sequence[float]) -> tuple[float, ...]:
    """A non-empty, sorted grid of numbers > 0."""
    if len(values) == 0:
        raise ConfigurationError(f"{name} must hold at least one number > 0")
    return tuple(sorted({positive(name, v) for v in values}))


def network_share(result: SimulationResult, plant: SinusoidallyDisturbedChain) -> float | None:
    """1 - RMS(W^T phi - d') / RMS(d') over the tail: how much of d' the network explains
    (None for a controller without a network estimating d', or without d')."""
    if "network_output" not in result.log_names or plant.disturbance_rate_bound == 0.0:
        return None
    tail = result.t >= result.t[0] + (1.0 - TAIL) * (result.t[-1] - result.t[0])
    rate = plant.disturbance_rate(result.t[tail])
    error = result.network_output[tail] - rate
    return float(1.0 - np.sqrt(np.mean(error**2)) / np.sqrt(np.mean(rate**2)))


def adaptation_probe(contenders: Sequence[Contender]) -> Contender:
    """The paper's model-based law of the design, with gamma1 divided by `FAST_ADAPTATION`."""
    paper = next(c for c in contenders if c.label == "model-based (paper)")
    gamma = float(paper.params["gamma"]) / FAST_ADAPTATION
    return Contender(
        f"model-based, gamma1 = {gamma:g}",
        paper.kind,
        {**paper.params, "gamma": gamma},
        f"{paper.design}, adaptation {FAST_ADAPTATION:g} times faster",
        paper.limit,
    )


def sweep_point(contender: Contender, controller: Any, plant: SinusoidallyDisturbedChain, T: float, tol: float) -> SweepPoint:
    """Run one controller under the plant's disturbance."""
    result, failure = run_controller(controller, plant, INITIAL_STATES[plant.n_states], T)
    band = math.inf if failure else residual_band(result.t, result.x, TAIL)
    learns_rate = contender.kind.startswith("model-based")
    return SweepPoint(
        amplitude=plant.amplitude,
        frequency=plant.frequency,
        converged=band < tol,
        residual_band=band,
        admitted=contender.limit.admits(plant.amplitude, plant.frequency),
        failure=failure,
        network_share=network_share(result, plant) if learns_rate and not failure else None,
    )


def disturbance_sweep(
    case: int,
    amplitudes: Sequence[float] = DEFAULT_AMPLITUDES,
    frequencies: Sequence[float] = DEFAULT_FREQUENCIES,
    plant_name: str = PAPER_PLANT,
    Ts: float = SWEEP_TS,
    T: float = HORIZON,
    tol: float = SWEEP_TOL,
    on_progress: Callable[[int, int], None] | None = None,
) -> DisturbanceSweep:
    """Run every contender of Case `case` (designed for the plant's own disturbance) under each
    d = A sin(omega t) of the grid; `on_progress(done, total)` after each run."""
    grid_a, grid_w = grid_values("amplitudes", amplitudes), grid_values("frequencies", frequencies)
    plant = comparison_plant(case, plant_name)
    design = matched_design(case, plant)
    rule = (*design.rule, f"probe: the model-based law with gamma1 / {FAST_ADAPTATION:g}, to see what faster learning gives")
    sweep = DisturbanceSweep(case, plant_name, positive("Ts", Ts), positive("T", T), positive("tol", tol), grid_a, grid_w, rule)
    contenders = list(design.contenders)
    probe = adaptation_probe(contenders)
    contenders.insert(next(i for i, c in enumerate(contenders) if c.kind == "feng-2014"), probe)
    total = len(contenders) * len(grid_a) * len(grid_w)
    for contender in contenders:
        controller = build_controller(contender.kind, plant, Ts, **contender.params)
        points = []
        for amplitude in grid_a:
            for frequency in grid_w:
                points.append(sweep_point(contender, controller, plant.with_disturbance(amplitude, frequency), T, tol))
                if on_progress is not None:
                    on_progress(len(sweep.rows) * len(grid_a) * len(grid_w) + len(points), total)
        sweep.rows.append(SweepRow(contender, points))
    return sweep


def sweep_figure(sweep: DisturbanceSweep) -> Figure:
    """One panel per controller over (omega, A): the residual band by colour, a red edge where it
    did not converge, a cross where the run stopped, the theory's bound dashed."""
    columns = min(5, len(sweep.rows))
    rows = math.ceil(len(sweep.rows) / columns)
    figure = Figure(figsize=(2.6 * columns + 1.2, 2.5 * rows + 0.8), layout="constrained")
    axes = figure.subplots(rows, columns, sharex=True, sharey=True, squeeze=False)
    norm = LogNorm(vmin=1e-7, vmax=1.0)
    palette = colormaps["viridis"]
    dense = np.geomspace(min(sweep.frequencies) / 1.5, max(sweep.frequencies) * 1.5, 100)
    mappable = None
    for axis, row in zip(axes.flat, sweep.rows, strict=False):
        stopped = [p for p in row.points if p.failure]
        ran = [p for p in row.points if not p.failure]
        mappable = axis.scatter(
            [p.frequency for p in ran],
            [p.amplitude for p in ran],
            c=[max(p.residual_band, 1e-7) for p in ran],
            cmap=palette,
            norm=norm,
            s=110,
            marker="s",
            edgecolors=["none" if p.converged else "tab:red" for p in ran],
            linewidths=1.6,
        )
        axis.scatter([p.frequency for p in stopped], [p.amplitude for p in stopped], marker="x", color="tab:red", s=60)
        axis.plot(dense, [row.contender.limit.amplitude_limit(w) for w in dense], "k--", linewidth=0.8)
        converged, total = sum(p.converged for p in row.points), len(row.points)
        axis.set_title(f"{row.contender.label}\n{converged}/{total} converge", fontsize="small")
        axis.set_xscale("log")
        axis.set_yscale("log")
        axis.set_ylim(min(sweep.amplitudes) / 2, max(sweep.amplitudes) * 2)
        axis.set_xlim(dense[0], dense[-1])
        axis.tick_params(labelsize="x-small")
    for axis in axes.flat[len(sweep.rows) :]:
        axis.set_visible(False)
    for axis in axes[-1]:
        axis.set_xlabel("omega (rad/s)", fontsize="small")
    for axis in axes[:, 0]:
        axis.set_ylabel("A", fontsize="small")
    if mappable is not None:
        figure.colorbar(mappable, ax=axes, label="residual band: max|x| over the last 20% (red edge: not converged)", shrink=0.8)
    figure.suptitle(
        f"Case {sweep.case}: d = A sin(omega t), designs for 0.1 sin(20 t); x: run stopped; dashed: the theory's bound "
        f"at the design's gain (Ts = {sweep.Ts:g} s, tol = {sweep.tol:g})",
        fontsize="small",
    )
    return figure


def _band(bands: np.ndarray, statistic: Callable[[np.ndarray], float]) -> str:
    if bands.size == 0:
        return "-"
    value = float(statistic(bands))
    return "diverged" if math.isinf(value) else f"{value:.1e}"


def _cell(point: SweepPoint, tol: float) -> str:
    if point.failure:
        return "diverged"
    text = f"{point.residual_band:.1e}"
    return text if point.converged else f"**{text}**"


def render_sweep_report(sweep: DisturbanceSweep, figure_name: str) -> str:
    """The markdown report: a summary per controller, then its grid of residual bands."""
    lines = [
        f"# Case {sweep.case}: disturbance sweep",
        "",
        f"d = A sin(omega t) with A in {list(sweep.amplitudes)} and omega in {list(sweep.frequencies)} rad/s; every controller "
        f"keeps its matched design for the paper's 0.1 sin(20 t). Ts = {sweep.Ts:g} s, T = {sweep.T:g} s. Converged: the run "
        f"did not stop and max_i |x_i| < {sweep.tol:g} over the last 20% (its residual band).",
        "",
        f"![sweep]({figure_name})",
        "",
        "| controller | needs | converged | theory's bound at its gain | inside: converged | inside: largest band "
        "| outside: converged | outside: median band |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in sweep.rows:
        inside, outside = row.count(True), row.count(False)
        converged = sum(p.converged for p in row.points)
        lines.append(
            f"| {row.contender.label} | {needs_text(row.contender.needs)} | {converged}/{len(row.points)} | "
            f"{row.contender.limit.text} (< {row.contender.limit.limit:.3g}) | {inside[0]}/{inside[1]} | "
            f"{_band(row.bands(True), np.max)} | {outside[0]}/{outside[1]} | {_band(row.bands(False), np.median)} |"
        )
    shares = [row for row in sweep.rows if any(p.network_share is not None for p in row.points)]
    if shares:
        lines += [
            "",
            "## The network's share of d'",
            "",
            "1 - RMS(W^T phi - d') / RMS(d') over the last 20% of each run "
            "(1: the network has learnt d'; 0: it explains none of it).",
            "",
        ]
        for row in shares:
            lines += [f"### {row.contender.label}", "", _grid_header(sweep)]
            for amplitude in sweep.amplitudes:
                cells = [p for p in row.points if p.amplitude == amplitude]
                lines.append(
                    f"| {amplitude:g} | "
                    + " | ".join("-" if p.network_share is None else f"{p.network_share:.2f}" for p in cells)
                    + " |"
                )
            lines.append("")
    lines += ["", "## Residual bands", "", "Bold: not converged.", ""]
    for row in sweep.rows:
        lines += [f"### {row.contender.label}", "", _grid_header(sweep)]
        for amplitude in sweep.amplitudes:
            cells = [p for p in row.points if p.amplitude == amplitude]
            lines.append(f"| {amplitude:g} | " + " | ".join(_cell(p, sweep.tol) for p in cells) + " |")
        lines.append("")
    lines += ["## Gain rule", "", *[f"- {line}" for line in sweep.rule], ""]
    return "\n".join(lines)


def _grid_header(sweep: DisturbanceSweep) -> str:
    header = "| A \\ omega | " + " | ".join(f"{w:g}" for w in sweep.frequencies) + " |"
    return header + "\n|---|" + "---|" * len(sweep.frequencies)


def write_sweep(sweep: DisturbanceSweep, out_dir: str | Path) -> list[Path]:
    """The sweep's figure and markdown report, atomically; their paths."""
    folder = Path(out_dir)
    figure_path = folder / f"{sweep.stem}.png"
    _io.draw_figure(lambda: sweep_figure(sweep), figure_path, dpi=110)
    report = folder / f"{sweep.stem}.md"
    _io.write_text(report, render_sweep_report(sweep, figure_path.name))
    return [figure_path, report]

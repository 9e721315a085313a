"""The paper's claims in a real loop: every controller of `fotsm compare` on Case N, with
compare's gain rule (or every controller of `fotsm run manipulator` on the two-link arm, with
its gains), under sensor noise, quantization, measurement delay, actuator saturation and other
sample periods, several noise seeds a point.

Axes (each varied alone from the ideal loop: compare's Ts = 1e-4 and T = 10 s; the arm's
Ts = 1e-3 and T = 10 s, its errors measured against the reference):

- Gaussian noise of standard deviation sigma on every measured state, 1e-7 .. 1e-2;
- quantization of every state to a resolution, 1e-6 .. 1e-3 and an encoder's 2 pi / 4096;
- a measurement delay of 1 .. 5 samples;
- saturation at 100, 50 and 25 % of the controller's unconstrained max|u| (per input);
- the sample period Ts, 1e-4 .. 1e-2 (the ideal loop).

Per point it keeps the median over the seeds of the residual band (max|x_i| over the last
20%), the chattering index (total variation of u per second), max|u| and t_conv (1e-2), the
share of seeds that diverged (left |x_i| <= 100 or stopped), and the high-frequency share of u
above 50 Hz of seed 0 (from a stored run: the batch kernel keeps no samples). The paper's two
laws also run the noise axis with each estimator of x_n' (backward and filtered differences,
Levant's differentiator) and with the regularised power (widths 1e-4 and 1e-3).

Derived: the log-log slope of the band against sigma (where noise dominates the band: at
least 3x its ideal value) and against Ts (the accuracy order); the noise level at which each
controller's chattering index reaches ten times its ideal value (interpolated in log-log
between grid points).

The grid runs on the batch kernel (`BatchRun`): one call per controller and axis, seeds as
trajectories whose noise streams are keyed by the seed's index (common random numbers across
the grid).
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from fotsm import _io
from fotsm.catalog.controllers import build_controller
from fotsm.catalog.paper import DEFAULT_TS, HORIZON, INITIAL_STATES
from fotsm.controllers.base import SampledController
from fotsm.controllers.derivative import BackwardDifference, FilteredDifference, LevantDifferentiator
from fotsm.controllers.joint.tracking import tracking_reference
from fotsm.controllers.paper.adaptive import AdaptiveFOTSMController
from fotsm.errors import ConfigurationError
from fotsm.kernels.status import Status
from fotsm.manifold.surface import FOTSMManifold
from fotsm.metrics.chattering import high_frequency_share
from fotsm.simulation.batch import BAND, CHATTERING, MAX_U, STATUS, T_CONV, BatchRun
from fotsm.simulation.engine import PreparedRun
from fotsm.simulation.experiment import Experiment
from fotsm.simulation.figures import series_style
from fotsm.simulation.loop_models import ActuatorModel, SensorModel
from fotsm.studies.compare.design import comparison_plant, matched_design
from fotsm.studies.compare.run import DIVERGENCE_BOUND
from fotsm.studies.manipulator import CONTROLLERS as ARM_CONTROLLERS
from fotsm.studies.manipulator import DEFAULT_TS as ARM_TS
from fotsm.studies.manipulator import arm_input_gain_bound, manipulator_experiment

NOISE_STDS = (1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2)
RESOLUTIONS = (1e-6, 1e-5, 1e-4, 1e-3, 2 * math.pi / 4096)
DELAYS = (1, 2, 3, 4, 5)
SATURATIONS = (1.0, 0.5, 0.25)
SAMPLE_PERIODS = (1e-4, 3e-4, 1e-3, 3e-3, 1e-2)
SEEDS = 3
TOLERANCE = 1e-2
CUTOFF_HZ = 50.0
#: The band is noise-driven where it is at least this many times its ideal value.
NOISE_DOMINATED = 3.0
CHATTERING_GROWTH = 10.0
#: The estimators and regularisation widths the paper's laws also run on the noise axis.
ESTIMATORS = {
    "backward": BackwardDifference(),
    "filtered (tau 1 ms)": FilteredDifference(1e-3),
    "levant (r 1, L 1000)": LevantDifferentiator(1000.0, 1),
}
WIDTHS = (None, 1e-4, 1e-3)


@dataclass(frozen=True)
class Grid:
    """The study's axes (the defaults above), and the estimators and regularisation widths the
    paper's laws also run on the noise axis."""

    noise_stds: tuple[float, ...] = NOISE_STDS
    resolutions: tuple[float, ...] = RESOLUTIONS
    delays: tuple[int, ...] = DELAYS
    saturations: tuple[float, ...] = SATURATIONS
    sample_periods: tuple[float, ...] = SAMPLE_PERIODS
    estimators: tuple[tuple[str, Any], ...] = tuple(ESTIMATORS.items())
    widths: tuple[float | None, ...] = WIDTHS

    def noise_rows(self) -> list[Row]:
        """The ideal loop and the noise axis."""
        return [Row("ideal", 0.0), *(Row("noise_std", std, SensorModel(noise_std=std)) for std in self.noise_stds)]

    def loop_rows(self, unconstrained_u: np.ndarray) -> list[Row]:
        """The grid points of the noise, quantization, delay and saturation axes."""
        return [
            *self.noise_rows(),
            *(Row("resolution", step, SensorModel(resolution=step)) for step in self.resolutions),
            *(Row("delay", d, SensorModel(delay=d)) for d in self.delays),
            *(
                Row("saturation", share, actuator=ActuatorModel(u_max=tuple(share * unconstrained_u)))
                for share in self.saturations
            ),
        ]


PAPER_LAWS = ("model-based (paper)", "model-free (paper)")
#: The laws that also run with the implicit sign (docs/digital-sliding-mode.md), labelled
#: "<label>, implicit": compare's on Case N, the joint-space FOTSM laws on the arm.
IMPLICIT_LAWS = ("model-based (paper)", "model-free (paper)", "linear-smc", "super-twisting")
ARM_IMPLICIT_LAWS = ("multi-joint-model-based", "decentralised-model-free")
IMPLICIT = ", implicit"
#: The kinds whose implicit sign needs a nominal input gain b.
NOMINAL_B_KINDS = ("model-free", "decentralised-model-free")
AXES = ("ideal", "noise_std", "resolution", "delay", "saturation", "Ts")
MANIPULATOR = "manipulator"


@dataclass(frozen=True)
class Target:
    """What a study runs: its controllers by label, each as an experiment at a sample period,
    the rule of their gains, and which of them also run the estimators and regularisation."""

    title: str
    stem: str
    rule: tuple[str, ...]
    labels: tuple[str, ...]
    make: Callable[[str, float], Experiment]
    Ts: float
    paper_laws: tuple[str, ...]


def implicit_options(kind: str, nominal_b: Any) -> dict[str, Any]:
    """The parameters that switch a kind to the implicit sign: `nominal_b` for the kinds that
    need it (`NOMINAL_B_KINDS`)."""
    return {"discretization": "implicit", **({"nominal_b": nominal_b} if kind in NOMINAL_B_KINDS else {})}


def case_target(case: int, T: float) -> Target:
    """The controllers of `fotsm compare --case N` on Case N's plant, with compare's gains, and
    `IMPLICIT_LAWS` again with the implicit sign (the model-free law with the plant's b)."""
    plant = comparison_plant(case)
    design = matched_design(case, plant)
    contenders = {c.label: c for c in design.contenders}
    x0 = INITIAL_STATES[plant.n_states]
    plant_b = next(c.params["b"] for c in design.contenders if "b" in c.params)

    def make(label: str, Ts: float) -> Experiment:
        contender = contenders[label.removesuffix(IMPLICIT)]
        params = {**contender.params, **(implicit_options(contender.kind, plant_b) if label.endswith(IMPLICIT) else {})}
        return Experiment(plant, build_controller(contender.kind, plant, Ts, **params), x0, T)

    labels = (*contenders, *(label + IMPLICIT for label in IMPLICIT_LAWS))
    return Target(f"Case {case}", f"case{case}", design.rule, labels, make, DEFAULT_TS, PAPER_LAWS)


def manipulator_target(T: float) -> Target:
    """The joint-space controllers of `fotsm run manipulator` on the two-link arm, and
    `ARM_IMPLICIT_LAWS` again with the implicit sign (the model-free law with
    `arm_input_gain_bound` as its nominal b)."""
    rule = tuple(f"{name}: {', '.join(f'{k} = {v}' for k, v in gains.items())}" for name, gains in ARM_CONTROLLERS.items())

    bound = arm_input_gain_bound()

    def make(label: str, Ts: float) -> Experiment:
        name = label.removesuffix(IMPLICIT)
        experiment = manipulator_experiment(name, Ts=Ts, T=T)
        if not label.endswith(IMPLICIT):
            return experiment
        return experiment.replace(controller=experiment.controller.replace(**implicit_options(name, bound)))

    labels = (*ARM_CONTROLLERS, *(name + IMPLICIT for name in ARM_IMPLICIT_LAWS))
    return Target("the two-link arm", MANIPULATOR, rule, labels, make, ARM_TS, ())


def study_target(case: int | str, T: float) -> Target:
    """The target of `fotsm robustness --case`: 1-4 or "manipulator"."""
    if case == MANIPULATOR:
        return manipulator_target(T)
    if str(case) in ("1", "2", "3", "4"):
        return case_target(int(case), T)
    raise ConfigurationError(f"case must be 1, 2, 3, 4 or {MANIPULATOR!r}; got {case!r}")


@dataclass(frozen=True)
class Point:
    """One controller at one point of one axis: medians over the seeds."""

    controller: str
    variant: str
    axis: str
    value: float
    band: float
    chattering: float
    high_frequency_share: float
    max_abs_u: float
    t_conv: float
    diverged: float

    def as_json(self) -> dict[str, Any]:
        """JSON-ready (inf and NaN become null)."""
        return {key: (None if isinstance(v, float) and not math.isfinite(v) else v) for key, v in self.__dict__.items()}


@dataclass
class Robustness:
    """The study of one case: every point, and what is derived from them."""

    title: str
    stem: str
    rule: tuple[str, ...]
    seeds: int
    T: float
    Ts: float
    noise_stds: tuple[float, ...]
    points: list[Point] = field(default_factory=list)

    def select(self, controller: str, axis: str, variant: str = "default") -> list[Point]:
        """The points of one controller on one axis, by value."""
        chosen = [p for p in self.points if p.controller == controller and p.axis == axis and p.variant == variant]
        return sorted(chosen, key=lambda p: p.value)

    def ideal(self, controller: str, variant: str = "default") -> Point:
        """The controller's ideal loop."""
        return self.select(controller, "ideal", variant)[0]

    @property
    def controllers(self) -> list[str]:
        """The controllers, in compare's order."""
        return list(dict.fromkeys(p.controller for p in self.points))

    @property
    def variants(self) -> list[str]:
        """The estimator and regularisation variants of the paper's laws."""
        return list(dict.fromkeys(p.variant for p in self.points if p.variant != "default"))

    def noise_slope(self, controller: str, variant: str = "default") -> float:
        """d log(band) / d log(sigma) where noise dominates the band; NaN with under two points."""
        floor = NOISE_DOMINATED * self.ideal(controller, variant).band
        chosen = [p for p in self.select(controller, "noise_std", variant) if p.diverged == 0 and p.band >= floor]
        return _slope([p.value for p in chosen], [p.band for p in chosen])

    def ts_slope(self, controller: str) -> float:
        """d log(band) / d log(Ts) over the sample periods that converged: the accuracy order."""
        chosen = [p for p in self.select(controller, "Ts") if p.diverged == 0 and p.band > 0]
        return _slope([p.value for p in chosen], [p.band for p in chosen])

    def tenfold_noise(self, controller: str, variant: str = "default") -> float:
        """The noise std at which the chattering index reaches 10x its ideal value: 0 if at the
        grid's first point already, inf if not within the grid or only where the loop diverges
        (see `divergence_noise`)."""
        target = CHATTERING_GROWTH * self.ideal(controller, variant).chattering
        previous = (0.0, self.ideal(controller, variant).chattering)
        for point in self.select(controller, "noise_std", variant):
            if point.diverged > 0.5:
                return math.inf
            if point.chattering >= target:
                low, low_tv = previous
                if low <= 0.0:
                    return 0.0
                fraction = math.log(target / low_tv) / math.log(point.chattering / low_tv)
                return float(10 ** (math.log10(low) + fraction * (math.log10(point.value) - math.log10(low))))
            previous = (point.value, point.chattering)
        return math.inf

    def divergence_noise(self, controller: str, variant: str = "default") -> float:
        """The smallest noise std at which most seeds diverge (inf: none in the grid)."""
        return next((p.value for p in self.select(controller, "noise_std", variant) if p.diverged > 0.5), math.inf)

    def as_json(self) -> dict[str, Any]:
        """Everything, for `--json`."""
        summary = [
            {
                "controller": name,
                "ideal_band": _finite(self.ideal(name).band),
                "ideal_chattering": _finite(self.ideal(name).chattering),
                "noise_slope": _finite(self.noise_slope(name)),
                "ts_slope": _finite(self.ts_slope(name)),
                "tenfold_chattering_noise": _finite(self.tenfold_noise(name)),
                "divergence_noise": _finite(self.divergence_noise(name)),
            }
            for name in self.controllers
        ]
        variants = [
            {
                "controller": name,
                "variant": variant,
                "ideal_band": _finite(self.ideal(name, variant).band),
                "ideal_chattering": _finite(self.ideal(name, variant).chattering),
                "noise_slope": _finite(self.noise_slope(name, variant)),
                "tenfold_chattering_noise": _finite(self.tenfold_noise(name, variant)),
                "divergence_noise": _finite(self.divergence_noise(name, variant)),
            }
            for name in self.controllers
            for variant in self.variants
            if self.select(name, "ideal", variant)
        ]
        return {
            "study": self.title,
            "rule": list(self.rule),
            "seeds": self.seeds,
            "T": self.T,
            "Ts": self.Ts,
            "summary": summary,
            "variants": variants,
            "points": [p.as_json() for p in self.points],
        }


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def _slope(x: Sequence[float], y: Sequence[float]) -> float:
    """The least-squares slope of log10 y against log10 x; NaN with fewer than two points."""
    if len(x) < 2:
        return math.nan
    return float(np.polyfit(np.log10(x), np.log10(y), 1)[0])


@dataclass(frozen=True)
class Row:
    """One grid point: its axis, value, and the loop models it runs with."""

    axis: str
    value: float
    sensor: SensorModel = field(default_factory=SensorModel)
    actuator: ActuatorModel = field(default_factory=ActuatorModel)


def run_rows(experiment: Experiment, rows: Sequence[Row], seeds: int, controller: str, variant: str) -> list[Point]:
    """Every row with `seeds` noise streams on the batch kernel (one call), and the HF share
    of seed 0 from a stored run."""
    batch = batch_run(experiment)
    n, m, Ts = experiment.plant.n_states, experiment.plant.n_inputs, experiment.Ts
    sensors = np.array([row.sensor.packed(n) for row in rows for _ in range(seeds)])
    actuators = np.array([row.actuator.packed(m, Ts) for row in rows for _ in range(seeds)])
    keys = np.tile(np.arange(seeds, dtype=np.int64), len(rows))
    metrics = batch.execute(
        np.tile(experiment.x0, (len(keys), 1)), sensor_params=sensors, actuator_params=actuators, trajectories=keys
    )
    points = []
    for i, row in enumerate(rows):
        block = metrics[i * seeds : (i + 1) * seeds]
        ok = block[:, STATUS] == Status.OK
        band, chattering, max_u, t_conv = (
            float(np.median(block[ok, column])) if ok.any() else math.inf for column in (BAND, CHATTERING, MAX_U, T_CONV)
        )
        share = high_frequency_share_of(stored_inputs(experiment.replace(sensor=row.sensor, actuator=row.actuator)), Ts)
        diverged = float(np.mean(~ok))
        points.append(Point(controller, variant, row.axis, float(row.value), band, chattering, share, max_u, t_conv, diverged))
    return points


def batch_run(experiment: Experiment) -> BatchRun:
    """The batch kernel for `experiment`, on the tracking errors of a tracking controller."""
    return BatchRun(experiment, TOLERANCE, divergence_bound=DIVERGENCE_BOUND, reference=tracking_reference(experiment.controller))


def stored_inputs(experiment: Experiment) -> np.ndarray:
    """The inputs of the run with noise stream 0, up to where it stopped."""
    prepared = PreparedRun(experiment, divergence_bound=DIVERGENCE_BOUND)
    status, k = prepared.execute(trajectory=0)
    return prepared.u_out if status == Status.OK else prepared.u_out[: k + 1]


def high_frequency_share_of(inputs: np.ndarray, Ts: float) -> float:
    """The HF share above `CUTOFF_HZ` of stored inputs (NaN for fewer than two samples)."""
    return high_frequency_share(inputs, Ts, CUTOFF_HZ) if inputs.shape[0] > 1 else math.nan


def ts_points(target: Target, label: str, periods: Sequence[float]) -> list[Point]:
    """The ideal loop at each sample period (deterministic: one run each)."""
    points = []
    for Ts in periods:
        experiment = target.make(label, Ts)
        row = batch_run(experiment).execute(experiment.x0)[0]
        ok = row[STATUS] == Status.OK
        points.append(
            Point(
                label,
                "default",
                "Ts",
                Ts,
                row[BAND] if ok else math.inf,
                row[CHATTERING] if ok else math.inf,
                math.nan,
                row[MAX_U],
                row[T_CONV],
                0.0 if ok else 1.0,
            )
        )
    return points


def variant_controllers(controller: AdaptiveFOTSMController, grid: Grid) -> dict[str, SampledController]:
    """A paper law with each estimator of x_n' and each regularisation width of the grid."""
    manifold = controller.manifold
    variants = {}
    for estimator_name, estimator in grid.estimators:
        for width in grid.widths:
            regularised = FOTSMManifold(manifold.beta, manifold.alpha, regularization=width, check_alpha=False)
            name = estimator_name + ("" if width is None else f", regularised {width:g}")
            variants[name] = controller.replace(derivative=estimator, manifold=regularised)
    return variants


def robustness(
    case: int | str,
    seeds: int = SEEDS,
    T: float = HORIZON,
    on_progress: Callable[[int, int, str], None] | None = None,
    grid: Grid = Grid(),
) -> Robustness:
    """The study of Case `case` (1-4) or of "manipulator" over `grid`; `on_progress(done,
    total, what)` after each controller's block."""
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise ConfigurationError(f"seeds must be an integer >= 1; got {seeds!r}")
    target = study_target(case, T)
    study = Robustness(target.title, target.stem, target.rule, seeds, T, target.Ts, grid.noise_stds)
    tasks = len(target.labels) + len(target.paper_laws)
    done = 0
    for label in target.labels:
        experiment = target.make(label, target.Ts)
        ideal_inputs = stored_inputs(experiment)
        unconstrained = np.max(np.abs(ideal_inputs), axis=0)
        study.points += run_rows(
            experiment, grid.loop_rows(np.where(unconstrained > 0, unconstrained, 1.0)), seeds, label, "default"
        )
        study.points += ts_points(target, label, grid.sample_periods)
        done += 1
        if on_progress is not None:
            on_progress(done, tasks, label)
    for label in target.paper_laws:
        experiment = target.make(label, target.Ts)
        law = experiment.controller
        assert isinstance(law, AdaptiveFOTSMController), "the paper's laws adapt a network on a manifold"
        for variant, changed in variant_controllers(law, grid).items():
            study.points += run_rows(experiment.replace(controller=changed), grid.noise_rows(), seeds, label, variant)
        done += 1
        if on_progress is not None:
            on_progress(done, tasks, f"{label}: estimators and regularisation")
    return study


# --- figures and report ---------------------------------------------------------------------


def _log_axis(axis: Any, xlabel: str, ylabel: str, title: str) -> None:
    axis.set_xscale("log")
    axis.set_yscale("log")
    axis.set_xlabel(xlabel)
    axis.set_ylabel(ylabel)
    axis.set_title(title)
    axis.grid(True, which="both", alpha=0.3)


def _curve(points: list[Point], attribute: str) -> tuple[list[float], list[float]]:
    kept = [p for p in points if p.diverged < 1 and math.isfinite(getattr(p, attribute)) and getattr(p, attribute) > 0]
    return [p.value for p in kept], [getattr(p, attribute) for p in kept]


def noise_figure(study: Robustness) -> Figure:
    """Band and chattering index against the noise std, every controller, slopes in the legend."""
    figure = Figure(figsize=(12, 5), layout="constrained")
    band_axis, tv_axis = figure.subplots(1, 2)
    for index, name in enumerate(study.controllers):
        style = series_style(index)
        x, y = _curve(study.select(name, "noise_std"), "band")
        band_axis.plot(x, y, marker="o", markersize=3, **style, label=f"{name} (slope {study.noise_slope(name):.2f})")
        band_axis.axhline(study.ideal(name).band, color=style["color"], linestyle=":", linewidth=0.7)
        x, y = _curve(study.select(name, "noise_std"), "chattering")
        tv_axis.plot(x, y, marker="o", markersize=3, **style, label=name)
    _log_axis(band_axis, "noise std", "residual band", f"{study.title}: band against noise (dotted: ideal)")
    _log_axis(tv_axis, "noise std", "total variation of u (1/s)", f"{study.title}: chattering against noise")
    band_axis.legend(fontsize="x-small")
    tv_axis.legend(fontsize="x-small")
    return figure


def ts_figure(study: Robustness) -> Figure:
    """Band against Ts (ideal loop), the fitted accuracy order in the legend."""
    figure = Figure(figsize=(7, 5), layout="constrained")
    axis = figure.subplots()
    for index, name in enumerate(study.controllers):
        x, y = _curve(study.select(name, "Ts"), "band")
        axis.plot(x, y, marker="o", markersize=3, **series_style(index), label=f"{name} (order {study.ts_slope(name):.2f})")
    _log_axis(axis, "Ts (s)", "residual band", f"{study.title}: band against the sample period (ideal loop)")
    axis.legend(fontsize="x-small")
    return figure


def variants_figure(study: Robustness) -> Figure:
    """The paper's laws with each estimator and regularisation: band and chattering against noise."""
    figure = Figure(figsize=(12, 9), layout="constrained")
    axes = figure.subplots(2, 2)
    laws = [name for name in study.controllers if any(study.select(name, "ideal", v) for v in study.variants)]
    for column, name in enumerate(laws):
        for variant in study.variants:
            for row, attribute in enumerate(("band", "chattering")):
                x, y = _curve(study.select(name, "noise_std", variant), attribute)
                axes[row, column].plot(x, y, marker="o", markersize=3, label=variant)
        _log_axis(axes[0, column], "noise std", "residual band", name)
        _log_axis(axes[1, column], "noise std", "total variation of u (1/s)", name)
        axes[0, column].legend(fontsize="x-small")
    return figure


def _number(value: float) -> str:
    if value is None or not math.isfinite(value):
        return "-"
    return f"{value:.3g}"


def _noise_level(value: float, grid: Sequence[float]) -> str:
    """A noise level of the grid's range: below its first point, beyond its last, or a number."""
    if value == 0.0:
        return f"<= {grid[0]:g}"
    return f"> {grid[-1]:g}" if math.isinf(value) else f"{value:.3g}"


def _cell(point: Point) -> str:
    if point.diverged > 0.5:
        return "diverged"
    share = f" / {point.diverged:.0%} diverged" if point.diverged else ""
    return f"{_number(point.band)} / {_number(point.chattering)}{share}"


def render_report(study: Robustness) -> str:
    """The tables of the study, in Markdown."""
    lines = [f"# {study.title} in a real loop", "", "Gains:", *(f"- {r}" for r in study.rule), ""]
    lines += [
        f"{study.seeds} noise seeds a point, T = {study.T:g} s, Ts = {study.Ts:g} s unless varied; medians over seeds.",
        "",
        "| controller | ideal band | ideal TV (1/s) | HF share ideal / at noise 1e-5 | band slope vs noise "
        "| accuracy order (band vs Ts) | noise at 10x TV | diverges at noise |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name in study.controllers:
        ideal = study.ideal(name)
        noisy = [p for p in study.select(name, "noise_std") if p.value == 1e-5]
        shares = f"{_number(ideal.high_frequency_share)} / {_number(noisy[0].high_frequency_share) if noisy else '-'}"
        lines.append(
            f"| {name} | {_number(ideal.band)} | {_number(ideal.chattering)} | {shares} | {_number(study.noise_slope(name))} "
            f"| {_number(study.ts_slope(name))} | {_noise_level(study.tenfold_noise(name), study.noise_stds)} | {_noise_level(study.divergence_noise(name), study.noise_stds)} |"
        )
    lines += ["", "Each axis alone (band / TV of u in 1/s; medians over seeds):", ""]
    for axis in AXES[1:]:
        values = sorted({p.value for p in study.points if p.axis == axis and p.variant == "default"})
        lines += [
            f"**{axis}**",
            "",
            "| controller | " + " | ".join(f"{v:.3g}" for v in values) + " |",
            "|---|" + "---|" * len(values),
        ]
        for name in study.controllers:
            cells = [_cell(p) for p in study.select(name, axis)]
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
        lines.append("")
    if not study.variants:
        return "\n".join(lines) + "\n"
    lines += [
        "Estimators of x_n' and regularisation (paper's laws, noise axis):",
        "",
        "| controller | variant | ideal band | ideal TV | band slope vs noise | noise at 10x TV | diverges at noise | TV at 1e-5 |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name in study.controllers:
        for variant in [v for v in study.variants if study.select(name, "ideal", v)]:
            at = [p for p in study.select(name, "noise_std", variant) if p.value == 1e-5]
            lines.append(
                f"| {name} | {variant} | {_number(study.ideal(name, variant).band)} | {_number(study.ideal(name, variant).chattering)} "
                f"| {_number(study.noise_slope(name, variant))} | {_noise_level(study.tenfold_noise(name, variant), study.noise_stds)} "
                f"| {_noise_level(study.divergence_noise(name, variant), study.noise_stds)} | {_number(at[0].chattering) if at else '-'} |"
            )
    return "\n".join(lines) + "\n"


def write_robustness(study: Robustness, out_dir: str | Path) -> list[Path]:
    """Figures, report and JSON under `out_dir`; the paths written."""
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    stem = f"robustness_{study.stem}"
    written = []
    figures = [("noise", noise_figure), ("ts", ts_figure)] + ([("estimators", variants_figure)] if study.variants else [])
    for suffix, build in figures:
        path = folder / f"{stem}_{suffix}.png"
        if _io.draw_figure(functools.partial(build, study), path, dpi=110):
            written.append(path)
    report, data = folder / f"{stem}.md", folder / f"{stem}.json"
    _io.write_text(report, render_report(study))
    _io.write_text(data, json.dumps(study.as_json(), indent=1, allow_nan=False) + "\n")
    return [*written, report, data]

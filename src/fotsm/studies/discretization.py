"""Digital sliding mode: the explicit sign, the implicit (backward-Euler) one and the regularised
power, against the sample period, in the ideal loop and under measurement noise
(docs/digital-sliding-mode.md; `fotsm discretization`).

For Case N (1-4) the laws are compare's model-based and model-free laws (the paper's), the
linear SMC and the super-twisting algorithm, with compare's gains; for the two-link arm the two
joint-space FOTSM laws with `fotsm run manipulator`'s gains. Each law runs:

- `explicit`: the sign of the measured s (what fotsm always did);
- `implicit`: the sign of the predicted next s (`controllers.discretization`); the model-free
  laws with `nominal_b` the plant's b (Cases: b = 1; the arm: max (M^-1)_ii over its joint
  angles, `arm_input_gain_bound`);
- `regularised`: the paper's laws' explicit sign with the regularised power of width 1e-3.

at Ts = 1e-4 .. 1e-2, in the ideal loop and with Gaussian noise of std 1e-5 on every measured
state (3 seeds, medians). Per point: the residual band (max|x_i| over the last 20%, the arm:
of the angle errors), the total variation of u per second (compare's chattering index) and
t_conv(1e-2). Derived: the log-log slopes of band and TV against Ts. The model-free law also
runs, at the default Ts only, with a wrong nominal b (0.4, 0.6 and 2 times the true one): the
implicit prediction's sensitivity to b (stable in the layer for b^ > b/2).
"""

from __future__ import annotations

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
from fotsm.catalog.paper import HORIZON, INITIAL_STATES
from fotsm.errors import ConfigurationError
from fotsm.kernels.status import Status
from fotsm.manifold.surface import FOTSMManifold
from fotsm.simulation.batch import BAND, CHATTERING, STATUS, T_CONV
from fotsm.simulation.experiment import Experiment
from fotsm.simulation.loop_models import ActuatorModel, SensorModel
from fotsm.studies.compare.design import comparison_plant, matched_design
from fotsm.studies.manipulator import arm_input_gain_bound, manipulator_experiment
from fotsm.studies.robustness import MANIPULATOR, NOMINAL_B_KINDS, batch_run, implicit_options

SAMPLE_PERIODS = (1e-4, 3e-4, 1e-3, 3e-3, 1e-2)
NOISE_STD = 1e-5
SEEDS = 3
WIDTH = 1e-3
#: The wrong nominal b of the model-free law's sensitivity rows, as multiples of the true b.
NOMINAL_B_FACTORS = (0.4, 0.6, 2.0)
CASE_LAWS = ("model-based (paper)", "model-free (paper)", "linear-smc", "super-twisting")
ARM_LAWS = ("multi-joint-model-based", "decentralised-model-free")
PAPER_KINDS = ("model-based", "model-free", "multi-joint-model-based", "decentralised-model-free")
LOOPS = ("ideal", f"noise {NOISE_STD:g}")


@dataclass(frozen=True)
class Variant:
    """How a law's sign is discretised: `discretization`, a regularisation width (explicit only),
    and the nominal b as a multiple of the true one (implicit model-free laws)."""

    name: str
    discretization: str = "explicit"
    width: float | None = None
    nominal_b_factor: float = 1.0


EXPLICIT, IMPLICIT, REGULARISED = Variant("explicit"), Variant("implicit", "implicit"), Variant("regularised", width=WIDTH)


@dataclass(frozen=True)
class Law:
    """One law of the study: its label, kind, and its experiment at a sample period and variant."""

    label: str
    kind: str
    make: Callable[[float, Variant], Experiment]
    default_Ts: float

    @property
    def variants(self) -> tuple[Variant, ...]:
        return (EXPLICIT, IMPLICIT, REGULARISED) if self.kind in PAPER_KINDS else (EXPLICIT, IMPLICIT)


@dataclass(frozen=True)
class Point:
    """One law, variant, loop and Ts: medians over the seeds (one run for the ideal loop)."""

    law: str
    variant: str
    loop: str
    Ts: float
    band: float
    chattering: float
    t_conv: float
    diverged: float

    def as_json(self) -> dict[str, Any]:
        """JSON-ready (inf and NaN become null)."""
        return _io.finite_record(self.__dict__)


@dataclass
class Study:
    """Every point of one target, and the slopes derived from them."""

    title: str
    stem: str
    seeds: int
    T: float
    points: list[Point] = field(default_factory=list)

    def select(self, law: str, variant: str, loop: str) -> list[Point]:
        chosen = [p for p in self.points if (p.law, p.variant, p.loop) == (law, variant, loop)]
        return sorted(chosen, key=lambda p: p.Ts)

    def series(self) -> list[tuple[str, str]]:
        """(law, variant) pairs over the Ts grid, in order."""
        return list(dict.fromkeys((p.law, p.variant) for p in self.points if not p.variant.startswith("implicit, b^")))

    def slope(self, law: str, variant: str, loop: str, attribute: str) -> float:
        """d log(attribute) / d log(Ts) over the points that converged; NaN under two points."""
        kept = [p for p in self.select(law, variant, loop) if p.diverged < 0.5 and getattr(p, attribute) > 0]
        if len(kept) < 2:
            return math.nan
        x = np.log10([p.Ts for p in kept])
        y = np.log10([getattr(p, attribute) for p in kept])
        return float(np.polyfit(x, y, 1)[0])

    def as_json(self) -> dict[str, Any]:
        slopes = [
            {
                "law": law,
                "variant": variant,
                "loop": loop,
                "band_slope": _io.finite_or_none(self.slope(law, variant, loop, "band")),
                "tv_slope": _io.finite_or_none(self.slope(law, variant, loop, "chattering")),
            }
            for law, variant in self.series()
            for loop in LOOPS
        ]
        return {
            "study": self.title,
            "seeds": self.seeds,
            "T": self.T,
            "slopes": slopes,
            "points": [p.as_json() for p in self.points],
        }


def _options(kind: str, variant: Variant, b: Any) -> dict[str, Any]:
    """The plain parameters a variant adds to a kind's; b is the plant's input gain (a number,
    or one per joint)."""
    options: dict[str, Any] = {}
    if variant.discretization == "implicit":
        nominal = [variant.nominal_b_factor * v for v in b] if isinstance(b, list) else variant.nominal_b_factor * b
        options.update(implicit_options(kind, nominal))
    if variant.width is not None:
        options["regularization"] = variant.width
    return options


def case_laws(case: int, T: float) -> list[Law]:
    """compare's paper laws, linear SMC and super-twisting of Case `case`, with compare's gains."""
    plant = comparison_plant(case)
    contenders = {c.label: c for c in matched_design(case, plant).contenders}
    x0 = INITIAL_STATES[plant.n_states]

    def law(label: str) -> Law:
        contender = contenders[label]

        def make(Ts: float, variant: Variant) -> Experiment:
            params = {**contender.params, **_options(contender.kind, variant, 1.0)}
            return Experiment(plant, build_controller(contender.kind, plant, Ts, **params), x0, T)

        return Law(label, contender.kind, make, SAMPLE_PERIODS[0])

    return [law(label) for label in CASE_LAWS]


def arm_laws(T: float) -> list[Law]:
    """The joint-space FOTSM laws of `fotsm run manipulator` on the two-link arm."""
    bound = arm_input_gain_bound()

    def law(name: str) -> Law:
        def make(Ts: float, variant: Variant) -> Experiment:
            experiment = manipulator_experiment(name, Ts=Ts, T=T)
            options = _options(name, variant, bound)
            width = options.pop("regularization", None)
            controller = experiment.controller
            if width is not None:
                manifold = controller.manifolds[0]  # type: ignore[attr-defined]
                options["manifold"] = FOTSMManifold(manifold.beta, manifold.alpha, regularization=width, check_alpha=False)
            return experiment.replace(controller=controller.replace(**options))

        return Law(name, name, make, 1e-3)

    return [law(name) for name in ARM_LAWS]


def study_laws(case: int | str, T: float) -> tuple[str, str, list[Law]]:
    """(title, stem, laws) of `fotsm discretization --case`: 1-4 or "manipulator"."""
    if case == MANIPULATOR:
        return "the two-link arm", MANIPULATOR, arm_laws(T)
    if str(case) in ("1", "2", "3", "4"):
        return f"Case {case}", f"case{case}", case_laws(int(case), T)
    raise ConfigurationError(f"case must be 1, 2, 3, 4 or {MANIPULATOR!r}; got {case!r}")


def run_point(experiment: Experiment, law: str, variant: str, seeds: int) -> list[Point]:
    """The ideal loop and the noisy one (`seeds` noise streams) of `experiment`, in one batch call."""
    batch = batch_run(experiment)
    n, m, Ts = experiment.plant.n_states, experiment.plant.n_inputs, experiment.Ts
    sensors = np.array([SensorModel().packed(n)] + [SensorModel(noise_std=NOISE_STD).packed(n)] * seeds)
    actuators = np.array([ActuatorModel().packed(m, Ts)] * (1 + seeds))
    keys = np.array([0, *range(seeds)], dtype=np.int64)
    metrics = batch.execute(
        np.tile(experiment.x0, (1 + seeds, 1)), sensor_params=sensors, actuator_params=actuators, trajectories=keys
    )
    points = []
    for loop, block in zip(LOOPS, (metrics[:1], metrics[1:]), strict=True):
        ok = block[:, STATUS] == Status.OK
        band, chattering, t_conv = (float(np.median(block[ok, c])) if ok.any() else math.inf for c in (BAND, CHATTERING, T_CONV))
        points.append(Point(law, variant, loop, Ts, band, chattering, t_conv, float(np.mean(~ok))))
    return points


def discretization_study(
    case: int | str,
    seeds: int = SEEDS,
    T: float = HORIZON,
    on_progress: Callable[[int, int, str], None] | None = None,
    sample_periods: Sequence[float] = SAMPLE_PERIODS,
) -> Study:
    """The study of Case `case` (1-4) or of "manipulator"; `on_progress(done, total, what)`."""
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise ConfigurationError(f"seeds must be an integer >= 1; got {seeds!r}")
    title, stem, laws = study_laws(case, T)
    study = Study(title, stem, seeds, T)
    tasks = [(law, variant, Ts) for law in laws for variant in law.variants for Ts in sample_periods]
    tasks += [
        (law, Variant(f"implicit, b^ = {factor:g} b", "implicit", nominal_b_factor=factor), law.default_Ts)
        for law in laws
        if law.kind in NOMINAL_B_KINDS
        for factor in NOMINAL_B_FACTORS
    ]
    for done, (law, variant, Ts) in enumerate(tasks, start=1):
        study.points += run_point(law.make(Ts, variant), law.label, variant.name, seeds)
        if on_progress is not None:
            on_progress(done, len(tasks), f"{law.label}, {variant.name}, Ts {Ts:g}")
    return study


# --- report and figure ----------------------------------------------------------------------


def _number(value: float) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.3g}"


def _cell(point: Point | None, attribute: str) -> str:
    if point is None:
        return "-"
    if point.diverged > 0.5:
        return "diverged"
    value = getattr(point, attribute)
    if attribute == "t_conv" and not math.isfinite(value):
        return "not reached"
    return _number(value)


def render_report(study: Study) -> str:
    """The tables of the study, in Markdown."""
    periods = sorted({p.Ts for p in study.points if not p.variant.startswith("implicit, b^")})
    lines = [
        f"# {study.title}: explicit, implicit and regularised against Ts",
        "",
        f"T = {study.T:g} s; noise: std {NOISE_STD:g} on every measured state, median over {study.seeds} seeds.",
        "",
    ]
    for attribute, what in (
        ("band", "residual band"),
        ("chattering", "total variation of u (1/s)"),
        ("t_conv", "t_conv(1e-2) (s)"),
    ):
        lines += [
            f"**{what}** against Ts",
            "",
            "| law | variant | loop | "
            + " | ".join(f"{Ts:g}" for Ts in periods)
            + (" | slope |" if attribute != "t_conv" else " |"),
            "|---|---|---|" + "---|" * (len(periods) + (attribute != "t_conv")),
        ]
        for law, variant in study.series():
            for loop in LOOPS:
                by_ts = {p.Ts: p for p in study.select(law, variant, loop)}
                cells = [_cell(by_ts.get(Ts), attribute) for Ts in periods]
                slope = f" | {_number(study.slope(law, variant, loop, attribute))}" if attribute != "t_conv" else ""
                lines.append(f"| {law} | {variant} | {loop} | " + " | ".join(cells) + slope + " |")
        lines.append("")
    sensitivity = [p for p in study.points if p.variant.startswith("implicit, b^")]
    if sensitivity:
        lines += [
            "**The implicit model-free law with a wrong nominal b** (default Ts)",
            "",
            "| law | variant | loop | Ts | band | TV (1/s) | t_conv (s) |",
            "|---|---|---|---|---|---|---|",
        ]
        for p in sensitivity:
            lines.append(
                f"| {p.law} | {p.variant} | {p.loop} | {p.Ts:g} | {_cell(p, 'band')} | {_cell(p, 'chattering')} | {_cell(p, 't_conv')} |"
            )
        lines.append("")
    return "\n".join(lines)


def ts_figure(study: Study) -> Figure:
    """Band and TV against Ts for every law and variant, ideal (top) and noisy (bottom) loops."""
    figure = Figure(figsize=(12, 9), layout="constrained")
    axes = figure.subplots(2, 2)
    styles = {"explicit": "-", "implicit": "--", "regularised": ":"}
    colours: dict[str, str] = {}
    for law, variant in study.series():
        for row, loop in enumerate(LOOPS):
            for column, attribute in enumerate(("band", "chattering")):
                kept = [p for p in study.select(law, variant, loop) if p.diverged < 0.5 and getattr(p, attribute) > 0]
                if not kept:
                    continue
                line = axes[row, column].plot(
                    [p.Ts for p in kept],
                    [getattr(p, attribute) for p in kept],
                    linestyle=styles.get(variant, "-"),
                    marker="o",
                    markersize=3,
                    color=colours.get(law),
                    label=f"{law}, {variant} ({study.slope(law, variant, loop, attribute):.2f})",
                )[0]
                colours.setdefault(law, line.get_color())
    for row, loop in enumerate(LOOPS):
        for column, what in enumerate(("residual band", "total variation of u (1/s)")):
            axis = axes[row, column]
            axis.set_xscale("log")
            axis.set_yscale("log")
            axis.set_xlabel("Ts (s)")
            axis.set_ylabel(what)
            axis.set_title(f"{study.title}, {loop}: {what} (slope in the legend)")
            axis.grid(True, which="both", alpha=0.3)
            axis.legend(fontsize="xx-small")
    return figure


def write_study(study: Study, out_dir: str | Path) -> list[Path]:
    """The figure, the report and the JSON under `out_dir`; the paths written."""
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    stem = f"discretization_{study.stem}"
    figure, report, data = folder / f"{stem}.png", folder / f"{stem}.md", folder / f"{stem}.json"
    _io.save_figure(ts_figure(study), figure, dpi=110)
    _io.write_text(report, render_report(study))
    _io.write_text(data, json.dumps(study.as_json(), indent=1, allow_nan=False) + "\n")
    return [figure, report, data]

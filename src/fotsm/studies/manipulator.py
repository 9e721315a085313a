"""The manipulator experiment (Remark 7): the two-link benchmark arm tracking its reference
under the paper's two controllers and two baselines, optionally with a payload change.

The arm, its reference, disturbance and initial state are those of Feng, Yu, Man (2002) (see
`fotsm.systems.manipulator.feng_two_link_arm`). The FOTSM controllers use the paper's own
gains: Case 2's for the model-free law (beta = [10, 7], alpha = 9/16, k + eta = 40,
gamma2 = 50, chi = 5) and Case 1's for the model-based law (k + eta = 3, gamma1 = 50), on each
joint's errors; the computed-torque PD has the same poles (-2, -5) as the manifold's linear
part; the linear SMC has slope 5 and switching gain 5 (rad/s^2) with the exact sgn.

Metrics per joint (`fotsm.metrics.tracking.joint_metrics`), of the angle error
e_i = q_i - q_d,i: the RMS and max of |e_i| after the transient (from t = 2 s on, named so in
the output and the JSON keys, whenever the joint settles), the convergence time
(the last time |e_i| >= 1e-3 before any payload change), the recovery time after a payload
change (from the change to the last time |e_i| >= 1e-3; 0 if it never left), both "not
reached" unless the error then stays within 1e-3 over the dwell of `fotsm.metrics.online`,
the chattering index of tau_i (its total variation per second after the transient, in N m/s:
a torque switching by 2K at every sample scores 2K / Ts) and max |tau_i|.

Each controller's run writes its figure and its record (`manipulator_<controller>.json`: its
metrics and the setting it ran in); `report.md` is written from every record in the folder,
one table per setting, so that a run of some controllers keeps the others' results.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fotsm import _io
from fotsm._validation import format_array, non_negative, positive, positive_int, vector
from fotsm.catalog.controllers import build_controller
from fotsm.controllers.joint.tracking import tracking_reference
from fotsm.errors import ConfigurationError
from fotsm.metrics.online import DWELL_TEXT
from fotsm.metrics.report import format_time
from fotsm.metrics.tracking import MEASURED, JointMetrics, joint_metrics
from fotsm.signals import SignalVector
from fotsm.simulation.engine import simulate
from fotsm.simulation.experiment import Experiment
from fotsm.simulation.result import SimulationResult
from fotsm.systems.manipulator import FENG_INITIAL_STATE, feng_two_link_arm

if TYPE_CHECKING:  # matplotlib loads when a figure is drawn, not with `import fotsm` (0.3 s)
    from matplotlib.figure import Figure

DEFAULT_TS = 1e-3
HORIZON = 10.0
REPORT = "report.md"
#: RK4 steps per sample: the arm's integration error over 2 s with a held torque is 2e-9 rad
#: with 1, 1e-10 with 2 and 7e-12 with 4 (against 64), far below the tracking tolerances.
SUBSTEPS = 2
TRANSIENT = 2.0
TOLERANCE = 1e-3

#: Each controller's design, as plain registry parameters (the reference is added).
CONTROLLERS: dict[str, dict[str, object]] = {
    "decentralised-model-free": dict(alpha="9/16", beta=[10.0, 7.0], k_eta=40.0, gamma=50.0, chi=5.0),
    "multi-joint-model-based": dict(alpha="9/16", beta=[10.0, 7.0], k_eta=3.0, gamma=50.0),
    "computed-torque-pd": dict(kp=10.0, kd=7.0),
    "joint-linear-smc": dict(lam=5.0, k=5.0),
}
#: The controllers with a nominal model, which `model_scale` makes wrong.
WITH_MODEL = ("multi-joint-model-based", "computed-torque-pd", "joint-linear-smc")


@dataclass(frozen=True)
class PayloadChange:
    """The tip payload steps from 0 to `mass` (kg) at time `at` (s)."""

    mass: float
    at: float

    def __post_init__(self) -> None:
        non_negative("payload mass", self.mass)
        non_negative("payload change time", self.at)

    @classmethod
    def parse(cls, text: str) -> PayloadChange:
        """From "KG@T", e.g. "0.75@5"."""
        match = re.fullmatch(r"\s*([0-9.eE+-]+)\s*@\s*([0-9.eE+-]+)\s*", str(text))
        try:
            if match is None:
                raise ValueError
            return cls(float(match.group(1)), float(match.group(2)))
        except (ValueError, ConfigurationError):
            raise ConfigurationError(
                f"--payload-change must be KG@T with KG >= 0 (kg) and T >= 0 (s), e.g. 0.75@5; got {text!r}"
            ) from None

    def __str__(self) -> str:
        return f"{self.mass:g} kg at t = {self.at:g} s"


def _controller_name(name: str) -> str:
    if not isinstance(name, str) or name not in CONTROLLERS:
        raise ConfigurationError(f"controller must be one of {', '.join(CONTROLLERS)}; got {name!r}")
    return name


def initial_state(x0: Sequence[float] = FENG_INITIAL_STATE, joints: int = 2) -> tuple[float, ...]:
    """The arm's state (q, q') from `x0`: the joint angles q(0) (the arm at rest), or q(0) and
    the joint velocities q'(0)."""
    values = vector("x0", x0)
    if values.size == joints:
        values = np.concatenate([values, np.zeros(joints)])
    if values.size != 2 * joints:
        raise ConfigurationError(
            f"x0 must give the {joints} joint angles (at rest) or the {joints} angles and {joints} velocities; "
            f"got {values.size} values {format_array(values)}"
        )
    return tuple(float(v) for v in values)


def arm_input_gain_bound() -> list[float]:
    """max over q1, q2 in [-pi, pi] (41 x 41 grid) of each (M(q)^-1)_ii of the two-link arm: the
    nominal b of the decentralised model-free law's implicit sign (an upper bound on each joint's
    input gain)."""
    arm = feng_two_link_arm()
    angles = np.linspace(-np.pi, np.pi, 41)
    diagonals = [np.diag(np.linalg.inv(arm.mass_matrix([a, b]))) for a in angles for b in angles]
    return [float(v) for v in np.max(diagonals, axis=0)]


def manipulator_experiment(
    controller: str = "decentralised-model-free",
    *,
    payload_change: PayloadChange | None = None,
    model_scale: float = 1.0,
    Ts: float = DEFAULT_TS,
    T: float = HORIZON,
    substeps: int = SUBSTEPS,
    x0: Sequence[float] = FENG_INITIAL_STATE,
) -> Experiment:
    """The benchmark arm from `x0` (default: Feng et al.'s initial state; see `initial_state`)
    under `controller` (a name of `CONTROLLERS`); the nominal model of the model-based ones has
    every mass, inertia and friction coefficient times `model_scale` (0.7: 30% too light)."""
    name = _controller_name(controller)
    arm = feng_two_link_arm()
    if payload_change is not None and not isinstance(payload_change, PayloadChange):
        raise ConfigurationError(f"payload_change must be a PayloadChange(mass, at) or None; got {payload_change!r}")
    plant = arm if payload_change is None else arm.with_payload_change(payload_change.mass, payload_change.at)
    params = dict(CONTROLLERS[name], reference="feng-2002")
    scale = positive("model_scale", model_scale)
    if name in WITH_MODEL and scale != 1.0:
        params["model_scale"] = scale
    law = build_controller(name, arm, positive("Ts", Ts), **params)  # the model knows no payload change
    return Experiment(
        plant,
        law,
        initial_state(x0, arm.n_joints),
        positive("T", T),
        substeps=positive_int("substeps", substeps),
        name=name,
        description=f"{name} on the {plant.name}",
    )


def tracking_figure(
    result: SimulationResult,
    reference: SignalVector,
    title: str,
    payload_change: PayloadChange | None = None,
    tol: float = TOLERANCE,
) -> Figure:
    """Joint angles against the reference, |tracking errors| on a log scale, and the torques."""
    from matplotlib.figure import Figure

    n = reference.size
    figure = Figure(figsize=(7.5, 7.2), layout="constrained")
    angles, errors, torques = figure.subplots(3, 1, sharex=True, height_ratios=(3, 3, 2))
    desired = reference.sample(result.t)
    colours = [f"C{i}" for i in range(n)]
    for i in range(n):
        angles.plot(result.t, result.x[:, i], color=colours[i], linewidth=1.4, label=f"$q_{i + 1}$")
        angles.plot(result.t, desired[:, i], color=colours[i], linestyle="--", linewidth=1.0, label=f"$q_{{d{i + 1}}}$")
        magnitude = np.maximum(np.abs(result.x[:, i] - desired[:, i]), 1e-12)
        errors.semilogy(result.t, magnitude, color=colours[i], linewidth=1.0, label=f"$|e_{i + 1}|$")
        torques.plot(result.t, result.inputs[:, i], color=colours[i], linewidth=1.0, label=f"$\\tau_{i + 1}$")
    errors.axhline(tol, color="tab:red", linestyle=":", linewidth=0.9, label=f"{tol:g} rad")
    for axis in (angles, errors, torques):
        if payload_change is not None:
            axis.axvline(payload_change.at, color="0.4", linestyle="-.", linewidth=0.8)
        axis.grid(True, alpha=0.3)
        axis.legend(loc="upper right", fontsize="small", ncols=2)
    angles.set_ylabel("joint angle (rad)")
    angles.set_title(title)
    errors.set_ylabel("tracking error (rad)")
    errors.set_ylim(1e-9, None)
    torques.set_ylabel("torque (N m)")
    torques.set_xlabel("time (s)" + ("" if payload_change is None else f"   (dash-dot: payload {payload_change})"))
    return figure


@dataclass(frozen=True)
class Setting:
    """What a run of the experiment was: sample period, horizon, start, nominal model, payload."""

    Ts: float
    T: float
    x0: tuple[float, ...]
    model_scale: float
    payload_change: PayloadChange | None

    def as_json(self) -> dict[str, object]:
        change = self.payload_change
        return {
            "Ts": self.Ts,
            "T": self.T,
            "x0": list(self.x0),
            "model_scale": self.model_scale,
            "payload_change": None if change is None else {"mass": change.mass, "at": change.at},
        }


@dataclass(frozen=True)
class ManipulatorOutcome:
    """One controller's run of the experiment: its metrics per joint, its figure and setting."""

    controller: str
    joints: tuple[JointMetrics, ...]
    figure: str
    wall_time: float
    setting: Setting | None = None

    def as_json(self) -> dict[str, object]:
        """The record of `fotsm run manipulator --json` and of `manipulator_<controller>.json`."""
        return {
            "controller": self.controller,
            "wall_time_s": self.wall_time,
            "transient_s": TRANSIENT,
            "joints": [j.as_json() for j in self.joints],
            "figure": self.figure,
            "setting": None if self.setting is None else self.setting.as_json(),
        }


def figure_name(controller: str) -> str:
    """The file name of `controller`'s figure."""
    return f"manipulator_{controller}.png"


def record_name(controller: str) -> str:
    """The file name of `controller`'s record."""
    return f"manipulator_{controller}.json"


def run_one(
    controller: str,
    out_dir: Path,
    *,
    payload_change: PayloadChange | None,
    model_scale: float,
    Ts: float,
    T: float,
    x0: Sequence[float] = FENG_INITIAL_STATE,
) -> ManipulatorOutcome:
    """Simulate one controller, measure it and write its figure."""
    experiment = manipulator_experiment(controller, payload_change=payload_change, model_scale=model_scale, Ts=Ts, T=T, x0=x0)
    result = simulate(experiment)
    reference = tracking_reference(experiment.controller)
    assert reference is not None, "every controller of the study tracks the reference"
    scale_note = f", nominal model x {model_scale:g}" if controller in WITH_MODEL and model_scale != 1.0 else ""
    _io.draw_figure(
        lambda: tracking_figure(result, reference, f"{controller} on the two-link arm{scale_note}", payload_change),
        out_dir / figure_name(controller),
        dpi=100,
    )
    change_at = None if payload_change is None else payload_change.at
    metrics = joint_metrics(result, reference, TRANSIENT, TOLERANCE, change_at)
    setting = Setting(Ts, T, initial_state(x0), model_scale, payload_change)
    return ManipulatorOutcome(controller, metrics, figure_name(controller), result.wall_time, setting)


def render_table(records: Iterable[Mapping[str, Any]], payload_change: bool) -> list[str]:
    """The markdown table of controller records (`ManipulatorOutcome.as_json`): one row per
    controller and joint; `payload_change`: whether their setting has one."""
    lines = [
        f"| controller | joint | RMS error after {TRANSIENT:g} s (rad) | max error after {TRANSIENT:g} s (rad) | "
        f"t_conv of \\|q_i - q_d,i\\| < {TOLERANCE:g} rad | recovery after the payload change | chattering: TV of tau (N m/s) | max abs tau (N m) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for record in records:
        for j in record["joints"]:
            recovery = format_time(j["recovery_time"]) if payload_change else "-"
            lines.append(
                f"| {record['controller']} | {j['joint']} | {_number(j['rms_error_after_transient'])} | "
                f"{_number(j['max_error_after_transient'])} | {format_time(j['convergence_time'])} | {recovery} | "
                f"{_number(j['chattering_after_transient'])} | {j['max_torque']:.3g} |"
            )
    return lines


def _number(value: float | None) -> str:
    """A record's metric for a table (null: no samples after the transient)."""
    return "-" if value is None else f"{value:.3g}"


def setting_text(setting: Mapping[str, Any]) -> list[str]:
    """The setting of a group of runs, in words."""
    state = tuple(setting["x0"])
    q0, dq0 = ", ".join(f"{v:g}" for v in state[:2]), ", ".join(f"{v:g}" for v in state[2:])
    start = f"q(0) = ({q0}) rad at rest" if not any(state[2:]) else f"q(0) = ({q0}) rad, q'(0) = ({dq0}) rad/s"
    change = setting["payload_change"]
    payload = "none" if change is None else str(PayloadChange(change["mass"], change["at"]))
    return [
        f"{start}; Ts = {setting['Ts']:g} s (zero-order hold), RK4 with {SUBSTEPS} substeps, {setting['T']:g} s.",
        f"Payload: {payload} (unknown to every controller).",
        f"Nominal model of the model-based controllers: the arm's parameters x {setting['model_scale']:g}.",
    ]


def render_report(records: Sequence[Mapping[str, Any]], ran: Iterable[str] = ()) -> str:
    """report.md from controller records: the arm, then one table per setting the records ran
    in (the runs of `ran` first), and every figure; which records are of earlier runs is said."""
    now = set(ran)
    groups: dict[str, list[Mapping[str, Any]]] = {}
    for record in sorted(records, key=lambda r: (r["controller"] not in now, list(CONTROLLERS).index(r["controller"]))):
        groups.setdefault(json.dumps(record["setting"], sort_keys=True), []).append(record)
    lines = [
        "# Two-link manipulator tracking (Remark 7)",
        "",
        "The benchmark arm of Feng, Yu, Man (2002): r1 = 1 m, r2 = 0.8 m, J1 = J2 = 5 kg m^2, m1 = 0.5 kg,",
        "m2 = 1.5 kg (point masses at the link ends), g = 9.81 m/s^2, reference",
        "q_d1 = 1.25 - 1.4 e^-t + 0.35 e^-4t, q_d2 = 1.25 + e^-t - 0.25 e^-4t, disturbance",
        "[2 sin t + 0.5 sin 200t, cos 2t + 0.5 sin 200t] N m.",
    ]
    for group in groups.values():
        names = [r["controller"] for r in group]
        earlier = [name for name in names if name not in now]
        heading = "This run" if not earlier else "An earlier run" if len(earlier) == len(names) else "This and earlier runs"
        lines += ["", f"## {heading}: {', '.join(names)}", ""]
        if earlier:
            lines += [f"Kept from earlier runs, with their records: {', '.join(record_name(name) for name in earlier)}.", ""]
        lines += [*setting_text(group[0]["setting"]), "", *render_table(group, group[0]["setting"]["payload_change"] is not None)]
    lines += [
        "",
        f"Measured: the {MEASURED} of each joint. t_conv: the last time |e_i| >= the tolerance before the payload",
        "change. Recovery: from the change to the last time |e_i| >= the tolerance (0: the error never left it).",
        f"Both need the error to stay within the tolerance after them, for at least {DWELL_TEXT} (else: not reached).",
        f"The RMS and max errors and the chattering are over t >= {TRANSIENT:g} s, whenever a joint settles (t_conv).",
        "Chattering: the total variation of tau_i per second; a torque switching by 2K at each sample scores 2K/Ts.",
        "",
        "## Figures",
        "",
    ]
    return "\n".join(lines + [f"![{r['controller']}]({r['figure']})" for group in groups.values() for r in group]) + "\n"


def read_records(folder: Path) -> dict[str, dict[str, Any]]:
    """The controller records in `folder`, by controller (a missing or unreadable one is left out)."""
    found = {name: _io.read_json_object(folder / record_name(name)) for name in CONTROLLERS}
    return {
        name: record
        for name, record in found.items()
        if record is not None and record.get("controller") == name and isinstance(record.get("setting"), dict)
    }


def run_manipulator(
    controllers: Sequence[str] = tuple(CONTROLLERS),
    out_dir: str | Path = "results/manipulator",
    *,
    payload_change: PayloadChange | None = None,
    model_scale: float = 1.0,
    Ts: float = DEFAULT_TS,
    T: float = HORIZON,
    x0: Sequence[float] = FENG_INITIAL_STATE,
    on_done: Callable[[ManipulatorOutcome], None] | None = None,
) -> list[ManipulatorOutcome]:
    """Run each controller; write its figure and record under `out_dir`, then `report.md`
    from every record there (those of earlier runs of other controllers kept); the outcomes."""
    names = [_controller_name(name) for name in controllers]
    folder = Path(out_dir)
    outcomes = []
    for name in names:
        outcome = run_one(name, folder, payload_change=payload_change, model_scale=model_scale, Ts=Ts, T=T, x0=x0)
        _io.write_text(folder / record_name(name), json.dumps(outcome.as_json(), indent=2) + "\n")
        outcomes.append(outcome)
        if on_done is not None:
            on_done(outcome)
    _io.write_text(folder / REPORT, render_report(list(read_records(folder).values()), names))
    return outcomes


def kept_records(folder: Path, ran: Iterable[str]) -> list[str]:
    """The controllers whose records in `folder` are of earlier runs."""
    done = set(ran)
    return [name for name in read_records(folder) if name not in done]

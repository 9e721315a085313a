"""`fotsm run TARGET`: an experiment file (.toml), or a built-in experiment by name ("manipulator")."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from fotsm._validation import positive
from fotsm.cli.app import app
from fotsm.cli.options import JsonFlag, OutFolder, SetOption, overrides, parse_numbers
from fotsm.cli.progress import progress_bar, say, show
from fotsm.errors import ConfigurationError
from fotsm.metrics.report import format_time
from fotsm.studies.manipulator import (
    CONTROLLERS,
    DEFAULT_TS,
    HORIZON,
    REPORT,
    TOLERANCE,
    TRANSIENT,
    ManipulatorOutcome,
    PayloadChange,
    initial_state,
    kept_records,
    record_name,
    run_manipulator,
)
from fotsm.studies.run_file import TRAJECTORY_FILES, FileRun, run_experiment_file
from fotsm.systems.manipulator import FENG_INITIAL_STATE

BUILTIN_TARGETS = ("manipulator",)


@app.command("run")
def run_command(
    target: Annotated[
        str,
        typer.Argument(
            help=f"An experiment file (.toml), or a built-in experiment: {', '.join(BUILTIN_TARGETS)}.",
            show_default=False,
            metavar="TARGET",
        ),
    ],
    controller: Annotated[
        list[str] | None,
        typer.Option("--controller", help=f"manipulator: run only this controller (repeatable): {', '.join(CONTROLLERS)}."),
    ] = None,
    payload_change: Annotated[
        str | None,
        typer.Option("--payload-change", metavar="KG@T", help="manipulator: add KG kg at the tip at time T s, e.g. 0.75@5."),
    ] = None,
    model_scale: Annotated[
        float | None,
        typer.Option("--model-scale", help="manipulator: the nominal masses and inertias x this (0.7: 30% too light)."),
    ] = None,
    Ts: Annotated[float | None, typer.Option("--Ts", help=f"manipulator: sample period (s), > 0 [{DEFAULT_TS:g}].")] = None,
    T: Annotated[float | None, typer.Option("--T", help=f"manipulator: horizon (s), > 0 [{HORIZON:g}].")] = None,
    x0: Annotated[
        str | None,
        typer.Option(
            "--x0",
            metavar="Q1,Q2[,DQ1,DQ2]",
            help="manipulator: the initial joint angles (rad, at rest), optionally with the velocities, e.g. 3,2.5 [1,1.5].",
        ),
    ] = None,
    trajectory: Annotated[
        str,
        typer.Option(
            metavar="|".join(TRAJECTORY_FILES),
            help="A file: write the trajectory (every signal at every sample) as trajectory.csv, trajectory.parquet, or not at all.",
        ),
    ] = "csv",
    set_fields: SetOption = None,
    out: OutFolder = None,
    as_json: JsonFlag = False,
) -> None:
    """Simulate an experiment file or a built-in experiment; write its figures and results.

    A file writes states.png, sliding.png, control.png, metrics.json and the trajectory (default: results/<file name>) and exits with 1 when the run stops early (the state diverges or becomes non-finite), after writing what it reached.

    "manipulator" runs the two-link benchmark under the joint-space controllers (default: results/manipulator): a figure, a record and a row of report.md per controller; a run of some controllers keeps the other controllers' results in the folder.
    """
    manipulator_options = {
        "--controller": controller,
        "--payload-change": payload_change,
        "--model-scale": model_scale,
        "--Ts": Ts,
        "--T": T,
        "--x0": x0,
    }
    if target in BUILTIN_TARGETS:
        file_options = [name for name, value in (("--set", set_fields), ("--trajectory", trajectory != "csv" or None)) if value]
        if file_options:
            raise ConfigurationError(f"{', '.join(file_options)} applies to an experiment file, not to the built-in {target!r}")
        _run_manipulator(
            controller,
            payload_change,
            1.0 if model_scale is None else model_scale,
            DEFAULT_TS if Ts is None else Ts,
            HORIZON if T is None else T,
            None if x0 is None else parse_numbers("--x0", x0),
            Path("results/manipulator") if out is None else out,
            as_json,
        )
        return
    if not target.endswith(".toml"):
        raise ConfigurationError(
            f"TARGET must be an experiment file (.toml) or one of {', '.join(BUILTIN_TARGETS)}; got {target!r}"
        )
    given = [name for name, value in manipulator_options.items() if value is not None]
    if given:
        verb = "applies" if len(given) == 1 else "apply"
        raise ConfigurationError(f"{', '.join(given)} {verb} only to the built-in manipulator experiment, not to a file")
    _run_file(run_experiment_file(target, out, trajectory, overrides(set_fields)), as_json)


def _run_file(run: FileRun, as_json: bool) -> None:
    for name in run.removed:
        say(f"removed {run.folder / name}: an earlier run's trajectory, which this run's would contradict")
    if as_json:
        show(json.dumps(run.as_json(), indent=2))
    else:
        metrics = run.as_json()["metrics"]
        measured = f" of the {metrics['measured']}" if run.tracking else ""
        show(f"{run.name}: convergence time{measured} by tolerance {_times(metrics)}; max |u| = {metrics['max_abs_u']:.4g}")
        for joint in metrics.get("joints", []):
            show(f"  joint {joint['joint']}: {_times(joint)}")
        say(f"figures, metrics.json{''.join(', ' + name for name in run.written_trajectory)}: {run.folder}")
    if run.stopped is not None:
        say(f"the run stopped early: {run.stopped}")
        raise typer.Exit(1)


def _run_manipulator(
    controller: list[str] | None,
    payload_change: str | None,
    model_scale: float,
    Ts: float,
    T: float,
    x0: list[float] | None,
    out: Path,
    as_json: bool,
) -> None:
    names = list(controller or CONTROLLERS)
    for name in names:
        if name not in CONTROLLERS:
            raise ConfigurationError(f"--controller must be one of {', '.join(CONTROLLERS)}; got {name!r}")
    change = None if payload_change is None else PayloadChange.parse(payload_change)
    positive("--model-scale", model_scale)
    positive("--Ts", Ts)
    if positive("--T", T) < Ts:
        raise ConfigurationError(f"--T must be at least one sample period --Ts = {Ts:g}; got {T:g}")
    state = initial_state(FENG_INITIAL_STATE if x0 is None else x0)
    with progress_bar() as bar:
        task = bar.add_task("manipulator: running the controllers", total=len(names))

        def done(outcome: ManipulatorOutcome) -> None:
            bar.advance(task)

        outcomes = run_manipulator(names, out, payload_change=change, model_scale=model_scale, Ts=Ts, T=T, x0=state, on_done=done)
    if as_json:
        record = {
            "experiment": "manipulator",
            "Ts": Ts,
            "T": T,
            "x0": list(state),
            "model_scale": model_scale,
            "payload_change": None if change is None else {"mass": change.mass, "at": change.at},
            "controllers": [o.as_json() for o in outcomes],
        }
        show(json.dumps(record, indent=2))
    else:
        for o in outcomes:
            worst = max(j.max_error for j in o.joints)
            settled = ", ".join(format_time(j.convergence_time) for j in o.joints)
            show(
                f"{o.controller}: max tracking error over t >= {TRANSIENT:g} s {worst:.3g} rad; "
                f"t_conv of each joint's error < {TOLERANCE:g} rad: {settled}"
            )
    say(f"figures, records and report: {out / REPORT}")
    kept = kept_records(out, names)
    if kept:
        say(
            f"{REPORT} keeps the results of earlier runs of {', '.join(f'{name} ({record_name(name)})' for name in kept)}, untouched"
        )


def _times(record: dict[str, Any]) -> str:
    """The record's t_conv_<tol> entries, e.g. "0.01: 1.374 s, 0.001: not reached"."""
    return ", ".join(f"{key.removeprefix('t_conv_')}: {format_time(v)}" for key, v in record.items() if key.startswith("t_conv_"))

"""`fotsm pil SOURCE`: the controller's C on an emulated Cortex-M4F, in closed loop with the
plant on the host (processor in the loop)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from fotsm import _io
from fotsm.cli.app import app
from fotsm.cli.export_c import PlantOption, PrecisionOption, controller_and_experiment, loop_text
from fotsm.cli.options import JsonFlag, SetOption, overrides
from fotsm.cli.progress import progress_bar, say, show
from fotsm.errors import ConfigurationError
from fotsm.export import c_files
from fotsm.export.pil import PilReport, run_pil


@app.command("pil")
def pil_command(
    source: Annotated[
        str,
        typer.Argument(
            help="An experiment file (.toml), or a controller file (.json) with --experiment.",
            show_default=False,
            metavar="SOURCE",
        ),
    ],
    name: Annotated[str, typer.Option(help="The C prefix of the controller's files and functions.")] = "controller",
    out: Annotated[Path | None, typer.Option(help="Output folder (default: results/pil/NAME-PRECISION).")] = None,
    precision: PrecisionOption = "double",
    duration: Annotated[
        float | None, typer.Option(help="Run this many seconds instead of the experiment's T.", show_default=False)
    ] = None,
    frozen: Annotated[
        bool, typer.Option("--frozen", help="Keep the network weights fixed on the target (adaptation rate 0), as export-c's.")
    ] = False,
    plant_from: PlantOption = None,
    set_fields: SetOption = None,
    as_json: JsonFlag = False,
) -> None:
    """Run the controller's C on qemu-system-arm -M mps2-an386 (a Cortex-M4F, hard float,
    newlib) in closed loop with the experiment's plant, and compare it with the host.

    Every sample the measurement goes to the target and u comes back (semihosting). It reports
    the agreement with Python's step() and with the same C on the host, fed the measurements
    the target read; the closed loop against the engine's run; instructions per step (a TCG
    plugin), text/data/bss and the stack. Writes the firmware and pil.json in the output
    folder; exits with 1 when the target is outside the tolerance of docs/c-export.md.
    """
    controller, experiment = controller_and_experiment(source, plant_from, overrides(set_fields))
    if experiment is None:
        raise ConfigurationError(f"a controller file has no plant: give one with --experiment FILE.toml (SOURCE {source!r})")
    if duration is not None:
        experiment = experiment.replace(T=duration)
    files = c_files(controller, name, precision, frozen)
    folder = out or Path("results/pil") / f"{name}-{precision}"
    samples = round(experiment.T / experiment.controller.Ts)
    with progress_bar() as bar:
        task = bar.add_task(f"PIL on the Cortex-M4F ({precision}{', weights frozen' if frozen else ''})", total=samples)
        report = run_pil(experiment, files, folder, lambda: bar.advance(task))
    summary = report.as_dict()
    _io.write_text(folder / "pil.json", json.dumps(summary, indent=2) + "\n")
    if as_json:
        show(json.dumps(summary, indent=2))
    else:
        for line in report_lines(report):
            show(line)
        say(f"report: {folder / 'pil.json'}")
    if not report.passed:
        raise typer.Exit(1)


def report_lines(report: PilReport) -> list[str]:
    """The PIL report as lines of text."""
    d = report.as_dict()
    lines = []
    for key, label in (("against_python", "Python step()"), ("against_host_c", "host C")):
        a = d[key]
        lines.append(
            f"against {label}: {a['bit_identical']} of {a['samples']} samples bit-identical (u and state), "
            f"max relative difference of u {a['max_relative_difference']:.3g}, {a['sign_flips']} flipped signs of s, "
            f"{a['status_mismatches']} status mismatches"
        )
    host = d["against_host_c"]
    lines.append(
        f"  u bit-identical to the host C's at {host['u_bit_identical']} samples, apart by at most "
        f"{host['max_u_difference_share']:.3g} of its largest value; the state apart by {host['max_state_difference']:.3g}"
    )
    for key, label in (("closed_loop", "target"), ("host_c_closed_loop", "host C")):
        lines.append(f"closed loop, {label}: {loop_text(d[key])}")
    cost = d["cost"]
    counts = cost["instructions_per_step"]
    if counts is not None:
        lines.append(
            f"instructions per step: {counts['min']} to {counts['max']} (mean {counts['mean']:.0f}), about "
            f"{counts['microseconds_at_168_MHz_one_per_cycle']:.3g} us at 168 MHz and one instruction a cycle "
            "(QEMU counts instructions, it models no cycles)"
        )
    c, image = cost["controller_object"], cost["firmware_image"]
    lines.append(
        f"sizes: controller text {c['text']} B, data {c['data']} B, bss {c['bss']} B; whole firmware (newlib, libm, "
        f"semihosting) text {image['text']} B, data {image['data']} B, bss {image['bss']} B"
    )
    stack = cost["stack_measured_bytes"]
    frames = ", ".join(f"{k} {v} B" for k, v in cost["stack_frames_bytes"].items())
    lines.append(
        f"stack: measured {'at least ' if stack['at_least'] else ''}{stack['max']} B per step (libm included); frames {frames}"
    )
    lines.append("PIL passed" if report.passed else "PIL FAILED: " + "; ".join(report.failures))
    return lines

"""`fotsm export-c SOURCE`: a controller as C99 files for a microcontroller, optionally verified."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from fotsm.cli.app import app
from fotsm.cli.options import JsonFlag, SetOption, overrides
from fotsm.cli.progress import say, show
from fotsm.controllers.base import SampledController
from fotsm.errors import ConfigurationError
from fotsm.export import export_c, load_source
from fotsm.export.precision import PRECISIONS
from fotsm.export.toolchains import ToolchainMissing, build_cortex_m4
from fotsm.export.verify import verify_export
from fotsm.files.overrides import Override
from fotsm.metrics.report import format_time
from fotsm.simulation.experiment import Experiment


def controller_and_experiment(
    source: str, plant_from: str | None, changes: tuple[Override, ...] = ()
) -> tuple[SampledController, Experiment | None]:
    """The controller of SOURCE and its experiment: SOURCE's own, or that of the experiment
    file `plant_from` (--experiment) with SOURCE's controller in place of the file's; `changes`
    (--set) apply to the experiment file (SOURCE's, else --experiment's)."""
    if changes and not source.endswith(".toml") and plant_from is None:
        raise ConfigurationError("--set overrides an experiment file's fields: give SOURCE.toml, or --experiment FILE.toml")
    controller, experiment = load_source(source, changes if source.endswith(".toml") else ())
    if plant_from is not None:
        experiment = load_source(plant_from, () if source.endswith(".toml") else changes)[1]
        if experiment is None:
            raise ConfigurationError(f"--experiment must be an experiment file (.toml); got {plant_from!r}")
        experiment = experiment.replace(controller=controller)
    return controller, experiment


SourceArgument = Annotated[
    str,
    typer.Argument(
        help="A controller file (.json, with its learned weights) or an experiment file (.toml).",
        show_default=False,
        metavar="SOURCE",
    ),
]
PrecisionOption = Annotated[str, typer.Option(help=f"Arithmetic of the C code: {' or '.join(PRECISIONS)}.")]
PlantOption = Annotated[
    str | None,
    typer.Option(
        "--experiment",
        metavar="FILE.toml",
        help="For a controller file: run it on this experiment file's plant and initial state.",
    ),
]


@app.command("export-c")
def export_c_command(
    source: SourceArgument,
    name: Annotated[str, typer.Option(help="The C prefix of the files and functions (NAME.h, NAME_step).")] = "fotsm_controller",
    out: Annotated[Path | None, typer.Option(help="Output folder (default: results/c/NAME).")] = None,
    precision: PrecisionOption = "double",
    frozen: Annotated[
        bool, typer.Option("--frozen", help="Keep the network weights fixed on the target (default: they adapt).")
    ] = False,
    verify: Annotated[
        bool, typer.Option("--verify", help="Compile on this machine and compare with Python sample by sample (SIL).")
    ] = False,
    plant_from: PlantOption = None,
    set_fields: SetOption = None,
    as_json: JsonFlag = False,
) -> None:
    """Write NAME.h, NAME.c and a README: C99, no heap, state in a struct the caller owns.

    --verify compiles them with the host compiler, feeds them and step() the same samples (a
    simulate() run's measurements for an experiment file, or for a controller file on the plant
    of --experiment, and random excursions) and runs the
    closed loop; it exits with 1 when they disagree. With arm-none-eabi-gcc installed it also
    builds them for a Cortex-M4F and reports the sizes.
    """
    controller, experiment = controller_and_experiment(source, plant_from, overrides(set_fields))
    written = export_c(controller, name, out or Path("results/c") / name, precision, frozen)
    report: dict[str, object] = {
        "folder": str(written.folder),
        "files": [str(p) for p in (written.header, written.source, written.readme)],
    }
    if verify:
        verification = verify_export(controller, written.files, experiment, frozen)
        report["verification"] = verification.as_dict()
        try:
            sizes = build_cortex_m4(written.files, written.folder / "cortex-m4")
            report["cortex_m4"] = {"text": sizes.text, "data": sizes.data, "bss": sizes.bss}
        except ToolchainMissing as missing:
            report["cortex_m4"] = f"skipped: {missing}"
    if as_json:
        show(json.dumps(report, indent=2))
    else:
        if verify:
            _show_verification(report)
        say(f"C files: {', '.join(report['files'])}")  # type: ignore[arg-type]
    if verify and not report["verification"]["passed"]:  # type: ignore[index]
        raise typer.Exit(1)


def _show_verification(report: dict[str, object]) -> None:
    verification: dict[str, dict[str, object] | None] = report["verification"]  # type: ignore[assignment]
    for key in ("trajectory", "excursions"):
        a = verification[key]
        if a is not None:
            show(
                f"{key}: {a['bit_identical']} of {a['samples']} samples bit-identical ({a['non_ok_samples']} refused by both), "
                f"max relative difference {a['max_relative_difference']:.3g}, {a['sign_flips']} flipped signs of s, "
                f"{a['status_mismatches']} status mismatches"
            )
    loop = verification["closed_loop"]
    if loop is not None:
        show(f"closed loop: {loop_text(loop)}")
    sizes = report["cortex_m4"]
    shown = f"text {sizes['text']} B, data {sizes['data']} B, bss {sizes['bss']} B" if isinstance(sizes, dict) else sizes
    show(f"Cortex-M4F build: {shown}")
    show("verification passed" if verification["passed"] else "verification FAILED")


def loop_text(loop: dict[str, Any]) -> str:
    """A closed loop against the engine's run (`LoopOutcome.as_dict()`), in words: "not
    reached" for a t_conv that was not, "not finite" for a band or difference that diverged."""

    def number(value: float | None) -> str:
        return "not finite" if value is None else f"{value:.4g}"

    stopped = "" if loop["stopped_at_sample"] < 0 else f"; STOPPED at sample {loop['stopped_at_sample']}"
    return (
        f"band {number(loop['band'])} (engine {number(loop['engine_band'])}), t_conv(1e-3) {format_time(loop['t_conv_1e-3'])} "
        f"(engine {format_time(loop['engine_t_conv_1e-3'])}), states apart by at most "
        f"{number(loop['max_state_difference'])}{stopped}"
    )

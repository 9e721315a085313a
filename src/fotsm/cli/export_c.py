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
from fotsm.export.rounding import ROUNDINGS, RoundingAgreement
from fotsm.export.toolchains import ToolchainMissing, build_cortex_m4
from fotsm.export.verify import Verification, verify_export
from fotsm.files.overrides import Override
from fotsm.metrics.report import format_time
from fotsm.simulation.experiment import Experiment
from fotsm.transpile.precision import PRECISIONS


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

#: What a passed verification means, in one line per precision.
CRITERIA = {
    "double": "every good sample bit-identical, every status the same, the closed loop the engine's run to the last bit",
    "single": (
        f"every output within its rounding allowance (the law in double on the C's float inputs and state, "
        f"{ROUNDINGS} roundings of 2^-24 along any path), every status the same, the closed loop run to the end"
    ),
}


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

    --verify compiles them with the host compiler, feeds them and step() the same samples (a simulate() run's measurements, of the experiment file or of --experiment for a controller file, and random excursions) and runs the closed loop. Double precision must agree bit for bit; single precision within an allowance derived from float's rounding, per sample and output. It exits with 1, naming the worst sample, when a check fails, or when it checked no sample.

    With arm-none-eabi-gcc installed it also builds them for a Cortex-M4F and reports the sizes.
    """
    controller, experiment = controller_and_experiment(source, plant_from, overrides(set_fields))
    written = export_c(controller, name, out or Path("results/c") / name, precision, frozen)
    report: dict[str, object] = {
        "folder": str(written.folder),
        "files": [str(p) for p in (written.header, written.source, written.tables, written.readme)],
    }
    verification = None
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
        if verification is not None:
            _show_verification(report, verification)
        say(f"C files: {', '.join(report['files'])}")  # type: ignore[arg-type]
    if verification is not None and not verification.passed:
        raise typer.Exit(1)


def _show_verification(report: dict[str, object], verification: Verification) -> None:
    for key, agreement in (("trajectory", verification.trajectory), ("excursions", verification.excursions)):
        if isinstance(agreement, RoundingAgreement):
            show(
                f"{key}: {agreement.checked} of {agreement.samples} samples checked ({agreement.refused_by_both} refused by both), "
                f"{agreement.beyond} beyond the rounding allowance, {agreement.status_mismatches} status mismatches; "
                f"nearest the allowance: {agreement.worst}"
            )
        elif agreement is not None:
            show(
                f"{key}: {agreement.bit_identical} of {agreement.samples} samples bit-identical ({agreement.failed_samples} refused by both), "
                f"max relative difference {agreement.max_relative:.3g}, {agreement.sign_flips} flipped signs of s, "
                f"{agreement.status_mismatches} status mismatches"
            )
    if verification.loop is not None:
        show(f"closed loop: {loop_text(verification.loop.as_dict())}")
    sizes = report["cortex_m4"]
    shown = f"text {sizes['text']} B, data {sizes['data']} B, bss {sizes['bss']} B" if isinstance(sizes, dict) else sizes
    show(f"Cortex-M4F build: {shown}")
    if verification.passed:
        show(f"verification passed: {CRITERIA[verification.precision]}")
        return
    show("verification FAILED:")
    for failure in verification.failures:
        show(f"  {failure}")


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

"""`fotsm export-fmu SOURCE`: a controller as an FMI 2.0 co-simulation FMU, optionally checked by FMPy."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from fotsm.cli.app import app
from fotsm.cli.export_c import PlantOption, PrecisionOption, SourceArgument, controller_and_experiment, loop_text
from fotsm.cli.options import JsonFlag, SetOption, overrides
from fotsm.cli.progress import say, show
from fotsm.export.fmu import export_fmu


@app.command("export-fmu")
def export_fmu_command(
    source: SourceArgument,
    name: Annotated[
        str, typer.Option(help="The FMU's model identifier: NAME.fmu, NAME.so and the C prefix.")
    ] = "fotsm_controller",
    out: Annotated[Path | None, typer.Option(help="Output folder (default: results/fmu).")] = None,
    precision: PrecisionOption = "double",
    check: Annotated[
        bool, typer.Option("--check", help="Validate with FMPy, and run it open and closed loop against fotsm (FMPy needed).")
    ] = False,
    fmi: Annotated[int, typer.Option("--fmi", help="The FMI version: 2 (2.0) or 3 (3.0).")] = 2,
    frozen: Annotated[
        bool,
        typer.Option("--frozen", help="Start the network weights' adaptation rates at 0 (they stay tunable parameters)."),
    ] = False,
    plant_from: PlantOption = None,
    set_fields: SetOption = None,
    as_json: JsonFlag = False,
) -> None:
    """Write NAME.fmu: FMI 2.0 (or 3.0) co-simulation, inputs x[1..n], outputs u[1..m], the
    logged signals (s first) and the status; the law's run-time gains as tunable parameters;
    sources/ holds the exported C and the FMI wrapper, and the binary is built here.

    --check runs FMPy's validate_fmu, FMPy's simulation fed the states of a simulate() run
    against step() (bit for bit in double), and a closed loop with FMPy driving the FMU against
    the engine's run; it exits with 1 when a check fails.
    """
    controller, experiment = controller_and_experiment(source, plant_from, overrides(set_fields))
    stop_time = None if experiment is None else experiment.T
    written = export_fmu(controller, name, out or Path("results/fmu"), precision, stop_time, fmi, frozen)
    report: dict[str, object] = {"fmu": str(written.fmu), "guid": written.guid, "fmi_version": f"{fmi}.0"}
    passed = True
    if check:
        from fotsm.export.fmu_check import check_fmu

        checked = check_fmu(written, controller, experiment)
        report["check"] = checked.as_dict()
        passed = checked.passed
    if as_json:
        show(json.dumps(report, indent=2))
    else:
        if check:
            _show_check(report["check"])  # type: ignore[arg-type]
        say(f"FMU: {written.fmu}")
    if not passed:
        raise typer.Exit(1)


def _show_check(check: dict[str, object]) -> None:
    problems: list[str] = check["fmpy_validation_problems"]  # type: ignore[assignment]
    show(f"FMPy validate_fmu: {'no problem' if not problems else '; '.join(problems)}")
    loop: dict[str, Any] | None = check["closed_loop"]  # type: ignore[assignment]
    if loop is not None:
        opened: dict[str, float] = check["open_loop"]  # type: ignore[assignment]
        show(
            f"FMPy's simulation fed the states of a fotsm run: u bit-identical to step() at {opened['bit_identical_u']} of "
            f"{opened['samples']} samples (largest difference {opened['max_u_difference']:.3g})"
        )
        tuned: dict[str, float] | None = check["tuned_open_loop"]  # type: ignore[assignment]
        if tuned is not None:
            show(
                f"the same with every tunable parameter x (1 + {tuned['relative_change']:g}): u bit-identical to "
                f"with_law_params' step() at {tuned['bit_identical_u']} of {tuned['samples']} samples, "
                f"u changed by the tuning at {tuned['u_changed_by_tuning']}"
            )
        show(f"closed loop, FMPy driving the FMU: {loop_text(loop)}")
    show("FMU check passed" if check["passed"] else "FMU check FAILED")

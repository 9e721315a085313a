"""`fotsm robustness`: the controllers of `fotsm compare` on paper Case N in a real loop (sensor
noise, quantization, delay, saturation, sample period), on the batch kernel."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from fotsm._validation import positive
from fotsm.catalog.paper import HORIZON
from fotsm.cli.app import app
from fotsm.cli.progress import show_study, with_progress
from fotsm.studies.robustness import SEEDS, render_report, robustness, study_target, write_robustness


@app.command("robustness")
def robustness_command(
    case: Annotated[
        str, typer.Option(help="The paper case, 1-4 (the controllers of compare), or 'manipulator' (the two-link arm).")
    ],
    out: Annotated[Path, typer.Option(help="Folder for the figures, the report and the JSON.")] = Path("results/robustness"),
    seeds: Annotated[int, typer.Option(min=1, max=100, help="Noise seeds per grid point.")] = SEEDS,
    T: Annotated[float, typer.Option("--T", help="Horizon (s), > 0.")] = HORIZON,
    as_json: Annotated[bool, typer.Option("--json", help="Print the results as one JSON object.")] = False,
) -> None:
    """Every controller of compare on Case N (or of the arm) under noise, quantization, delay, saturation, Ts.

    Writes log-log figures of the band and the chattering against noise and Ts, and a report.
    """
    positive("--T", T)
    study_target(case, T)  # a bad case is refused before any work
    study = with_progress(case, "real loops", lambda progress: robustness(case, seeds, T, progress))
    paths = write_robustness(study, out)
    show_study(study.as_json() if as_json else None, render_report(study), f"figures and report: {', '.join(map(str, paths))}")

"""`fotsm robustness`: the controllers of `fotsm compare` on paper Case N in a real loop (sensor
noise, quantization, delay, saturation, sample period), on the batch kernel."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from fotsm._validation import positive
from fotsm.catalog.paper import HORIZON
from fotsm.cli.app import app
from fotsm.cli.progress import progress_bar, say, show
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
    with progress_bar() as bar:
        task = bar.add_task(f"{case}: real loops", total=None)

        def progress(done: int, total: int, what: str) -> None:
            bar.update(task, completed=done, total=total, description=f"{case}: {what}")

        study = robustness(case, seeds, T, progress)
        paths = write_robustness(study, out)
    show(json.dumps(study.as_json(), indent=1) if as_json else render_report(study))
    say(f"figures and report: {', '.join(str(p) for p in paths)}")

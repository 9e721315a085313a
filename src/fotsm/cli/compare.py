"""`fotsm compare`: the paper's controllers against the baselines on the plant of one case, or
(`--disturbance-sweep`) over a grid of disturbances."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from fotsm._validation import positive
from fotsm.catalog.paper import DEFAULT_TS, HORIZON
from fotsm.cli.app import app
from fotsm.cli.options import parse_numbers
from fotsm.cli.progress import progress_bar, say, show
from fotsm.errors import ConfigurationError
from fotsm.studies.compare.design import PAPER_PLANT, comparison_plant
from fotsm.studies.compare.disturbance_sweep import (
    DEFAULT_AMPLITUDES,
    DEFAULT_FREQUENCIES,
    SWEEP_TOL,
    DisturbanceSweep,
    disturbance_sweep,
    grid_values,
    render_sweep_report,
    write_sweep,
)
from fotsm.studies.compare.report import render_table, write_comparison
from fotsm.studies.compare.run import Comparison, compare


@app.command("compare")
def compare_command(
    case: Annotated[int, typer.Option(min=1, max=4, help="The paper case (1-4) whose plant and gains to compare on.")],
    out: Annotated[Path, typer.Option(help="Folder for the figures and the report.")] = Path("results/compare"),
    plant: Annotated[
        str, typer.Option(help="'paper', or a built-in plant of the case's order, e.g. mismatch-2nd-order.")
    ] = PAPER_PLANT,
    Ts: Annotated[float, typer.Option("--Ts", help="Sample period (s), > 0.")] = DEFAULT_TS,
    T: Annotated[float, typer.Option("--T", help="Horizon (s), > 0.")] = HORIZON,
    sweep: Annotated[bool, typer.Option("--disturbance-sweep", help="Sweep d = A sin(omega t) over a grid instead.")] = False,
    amplitudes: Annotated[
        str | None, typer.Option(help="Sweep amplitudes A, comma-separated (with --disturbance-sweep).")
    ] = None,
    frequencies: Annotated[str | None, typer.Option(help="Sweep frequencies omega in rad/s, comma-separated.")] = None,
    tol: Annotated[float, typer.Option(help="Sweep: converged when max|x| stays below tol over the last 20%.")] = SWEEP_TOL,
    as_json: Annotated[bool, typer.Option("--json", help="Print the results as one JSON object.")] = False,
) -> None:
    """Every controller that applies on the plant of paper Case N, with matched gains.

    Writes figures of x, u and s and a table; with --disturbance-sweep, a robustness map.
    """
    positive("--Ts", Ts)
    positive("--T", T)
    positive("--tol", tol)
    comparison_plant(case, plant)
    if not sweep and (amplitudes is not None or frequencies is not None):
        raise ConfigurationError("--amplitudes and --frequencies need --disturbance-sweep")
    grid_a = grid_values("--amplitudes", DEFAULT_AMPLITUDES if amplitudes is None else parse_numbers("--amplitudes", amplitudes))
    grid_w = grid_values(
        "--frequencies", DEFAULT_FREQUENCIES if frequencies is None else parse_numbers("--frequencies", frequencies)
    )
    with progress_bar() as bar:
        task = bar.add_task(f"case {case}: {'disturbance sweep' if sweep else 'comparison'}", total=None)

        def progress(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        outcome: DisturbanceSweep | Comparison
        if sweep:
            outcome = disturbance_sweep(case, grid_a, grid_w, plant, Ts, T, tol, progress)
            paths = write_sweep(outcome, out)
            table = render_sweep_report(outcome, paths[0].name)
        else:
            outcome = compare(case, plant, Ts, T, progress)
            paths = write_comparison(outcome, out)
            table = "\n".join([*(f"- {line}" for line in outcome.design.rule), "", render_table(outcome)])
    show(json.dumps(outcome.as_json(), indent=2) if as_json else table)
    say(f"figures and report: {', '.join(str(p) for p in paths)}")

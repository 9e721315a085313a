"""`fotsm reproduce`: the paper's four cases."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from fotsm._validation import positive
from fotsm.catalog.paper import CASES, DEFAULT_TS
from fotsm.cli.app import app
from fotsm.cli.progress import progress_bar, say, show
from fotsm.studies.reproduce import REPORT, CaseOutcome, record_name, reproduce


@app.command("reproduce")
def reproduce_command(
    case: Annotated[int | None, typer.Option(min=1, max=4, help="Run only this case (1-4).")] = None,
    out: Annotated[
        Path, typer.Option(help="Folder for the figures, each case's record and report.md (which keeps the other cases).")
    ] = Path("results/paper"),
    Ts: Annotated[float, typer.Option("--Ts", help="Sample period (s), > 0.")] = DEFAULT_TS,
    as_json: Annotated[bool, typer.Option("--json", help="Print the results as one JSON object.")] = False,
) -> None:
    """Run the paper's Cases 1-4; write Figures 5-12 and report.md set against the paper.

    A run of one case (--case) rewrites that case's figures, record (case<N>.json) and rows of report.md, and keeps the cases of earlier runs in the folder; the report says which run each case is from.
    """
    cases = CASES if case is None else (case,)
    positive("--Ts", Ts)
    with progress_bar() as bar:
        task = bar.add_task("reproducing the paper's cases", total=len(cases))

        def done(outcome: CaseOutcome) -> None:
            bar.advance(task)

        run = reproduce(cases, out, Ts, on_case_done=done)
    if as_json:
        show(json.dumps({"cases": [o.as_json() for o in run.outcomes], "kept_from_earlier_runs": list(run.kept)}, indent=2))
    else:
        for o in run.outcomes:
            show(f"Case {o.case} ({o.controller}): claim {'holds' if o.holds else 'does NOT hold'}: {o.verdict}")
    say(f"figures and report: {out / REPORT}")
    if run.kept:
        kept = ", ".join(f"{case} ({record_name(case)})" for case in run.kept)
        say(f"{REPORT} keeps Case{'s' if len(run.kept) > 1 else ''} {kept} of an earlier run in {out}, untouched")

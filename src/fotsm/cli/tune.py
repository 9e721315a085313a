"""`fotsm tune FILE.toml`: the controller's free parameters of an experiment file's [tune] table,
optimised by optuna over the [sweep] scenarios, resumably, then validated on fresh scenarios."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from fotsm.cli.app import app
from fotsm.cli.options import (
    ExperimentFileArgument,
    JsonFlag,
    OutFolder,
    SchedulerOption,
    SetOption,
    WorkersOption,
    overrides,
)
from fotsm.cli.progress import say, show
from fotsm.studies.tune.report import feasible_text, few_feasible_warning, verdict, violations
from fotsm.studies.tune.result import run_prepared
from fotsm.studies.tune.run import prepare_tune

INFEASIBLE = 1


@app.command("tune")
def tune_command(
    file: ExperimentFileArgument,
    storage: Annotated[
        str | None,
        typer.Option(
            help="An optuna storage URL to share the study, such as postgresql://host/db, which needs its driver "
            "(pip install psycopg2-binary; default: sqlite in --out)."
        ),
    ] = None,
    trials: Annotated[
        int | None, typer.Option(min=1, help="Trials in all (default: \\[tune] trials); more continues a finished study.")
    ] = None,
    scheduler: SchedulerOption = None,
    workers: WorkersOption = None,
    set_fields: SetOption = None,
    out: OutFolder = None,
    as_json: JsonFlag = False,
) -> None:
    """Tune a controller's gains against objectives and constraints (the \\[tune] table).

    Every candidate runs the same \\[sweep] scenarios; the study is stored (SQLite in --out), so an interrupted tune resumes when run again.

    Writes into --out (default: results/<file name>-tune): tuned.toml, report.md, figures, and a validation sweep on fresh scenarios. Exits with 1 when no design meets the constraints.
    """
    prepared = prepare_tune(file, out, storage, overrides(set_fields))
    outcome = run_prepared(prepared, trials, workers, scheduler)
    problem = prepared.problem
    summary, choice = outcome.summary, outcome.choice
    for name in summary["removed"]:
        say(f"removed {prepared.folder / name}: an earlier tune's result in this folder, replaced by this tune's")
    say(f"{feasible_text(summary['feasible_trials'], summary['trials'])}")
    warning = few_feasible_warning(summary["feasible_trials"], summary["trials"])
    if warning:
        say(f"warning: {warning}")
    if as_json:
        show(json.dumps(summary, indent=2))
    elif choice.feasible:
        validation = outcome.validation
        assert validation is not None
        show(f"trial {choice.trial.number}: {prepared.folder / summary['tuned_file']}, report in {prepared.folder / 'report.md'}")
        show(
            verdict(validation.tuned.success_rate, choice.score.success_rate, problem.tune.constraints.success_rate).replace(
                "**", ""
            )
        )
        if validation.outcomes is not None:
            counts = validation.outcomes["tuned"]
            show(
                f"validation: {counts['converged']} of {validation.scenarios} fresh scenarios converged by the deadline, "
                f"{counts['not_converged']} did not, {counts['diverged']} diverged, {counts['stopped_early']} stopped early"
            )
    if not choice.feasible:
        say(f"no design meets the constraints; the least infeasible (trial {choice.trial.number}) violates:")
        for text in violations(choice.score, problem.tune.constraints):
            say(f"  {text}")
        raise typer.Exit(INFEASIBLE)

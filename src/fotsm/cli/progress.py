"""The CLI's two streams: results on stdout (`show`), progress and notes on stderr (`say`,
`progress_bar`, shared with the Python API: `fotsm.studies.progress`), so that
`fotsm ... > file` keeps the results and `--json` stays parseable. Neither wraps lines.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any, TypeVar

import typer

from fotsm.studies.progress import counted as counted
from fotsm.studies.progress import progress_bar as progress_bar
from fotsm.studies.progress import say as say
from fotsm.studies.progress import stderr as stderr

Done = TypeVar("Done")
#: What a study calls after each step: `progress(done, total, what)`.
Progress = Callable[[int, int, str], None]


def with_progress(label: str, description: str, work: Callable[[Progress], Done]) -> Done:
    """`work(progress)` under a progress bar that reads "label: description", then "label: what"
    for what each step reports."""
    with progress_bar() as bar:
        task = bar.add_task(f"{label}: {description}", total=None)

        def progress(done: int, total: int, what: str) -> None:
            bar.update(task, completed=done, total=total, description=f"{label}: {what}")

        return work(progress)


def show_study(as_json: dict[str, Any] | None, report: str, written: str) -> None:
    """A study's results on stdout (its JSON when given, else its report), then on stderr what
    was written where."""
    show(json.dumps(as_json, indent=1) if as_json is not None else report)
    say(written)


def show(line: str) -> None:
    """A line of the results on stdout, as it is."""
    typer.echo(line)

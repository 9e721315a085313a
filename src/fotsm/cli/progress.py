"""The CLI's two streams: results on stdout (`show`), progress and notes on stderr (`say`,
`progress_bar`), so that `fotsm ... > file` keeps the results and `--json` stays parseable.

Neither wraps lines: a line is written as it is, whatever the terminal's width or when the
stream is not a terminal at all (rich would otherwise wrap at 80 columns).
"""

from __future__ import annotations

import typer
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
)

stderr = Console(stderr=True, soft_wrap=True)


def progress_bar() -> Progress:
    """A rich progress bar that writes to stderr."""
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=stderr,
        transient=False,
    )


def say(line: str) -> None:
    """A note or progress line on stderr, as it is: never wrapped, no markup."""
    stderr.print(line, soft_wrap=True, markup=False, highlight=False)


def show(line: str) -> None:
    """A line of the results on stdout, as it is."""
    typer.echo(line)


def counted(number: int, noun: str, plural: str | None = None) -> str:
    """ "1 chunk", "3 chunks": the number and the noun, plural (`noun` + "s" unless given)
    unless the number is 1."""
    return f"{number} {noun if number == 1 else plural or noun + 's'}"

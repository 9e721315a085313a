"""Progress and notes on stderr, for the command line and the Python API alike: a rich progress
bar, and notes written as they are (never wrapped, no markup), whatever the terminal's width or
when the stream is not a terminal at all (rich would otherwise wrap at 80 columns)."""

from __future__ import annotations

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
)

stderr = Console(stderr=True, soft_wrap=True)


def progress_bar(disable: bool = False) -> Progress:
    """A rich progress bar that writes to stderr (nothing if `disable`)."""
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=stderr,
        transient=False,
        disable=disable,
    )


def say(line: str) -> None:
    """A note or progress line on stderr, as it is: never wrapped, no markup."""
    stderr.print(line, soft_wrap=True, markup=False, highlight=False)


def quiet(line: str) -> None:
    """A note not shown (`progress=False`)."""


def counted(number: int, noun: str, plural: str | None = None) -> str:
    """ "1 chunk", "3 chunks": the number and the noun, plural (`noun` + "s" unless given)
    unless the number is 1."""
    return f"{number} {noun if number == 1 else plural or noun + 's'}"

"""Progress bars on stderr, so that stdout stays clean for --json."""

from __future__ import annotations

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
)

stderr = Console(stderr=True)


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
    """One line on stderr, as it is: never wrapped, no markup."""
    stderr.print(line, soft_wrap=True, markup=False, highlight=False)

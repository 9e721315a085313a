"""The CLI's two streams: results on stdout (`show`), progress and notes on stderr (`say`,
`progress_bar`, shared with the Python API: `fotsm.studies.progress`), so that
`fotsm ... > file` keeps the results and `--json` stays parseable. Neither wraps lines.
"""

from __future__ import annotations

import typer

from fotsm.studies.progress import counted as counted
from fotsm.studies.progress import progress_bar as progress_bar
from fotsm.studies.progress import say as say
from fotsm.studies.progress import stderr as stderr


def show(line: str) -> None:
    """A line of the results on stdout, as it is."""
    typer.echo(line)

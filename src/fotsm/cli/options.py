"""Arguments and options shared by several commands, and the parsing of list options."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from fotsm.errors import ConfigurationError
from fotsm.files.overrides import Override, as_overrides

ExperimentFileArgument = Annotated[str, typer.Argument(help="An experiment file (.toml).", show_default=False, metavar="FILE")]
OutFolder = Annotated[
    Path | None, typer.Option(help="Folder for the results (default: a folder under results/ named after the file).")
]
JsonFlag = Annotated[bool, typer.Option("--json", help="Print the result as one JSON object on stdout.")]
SchedulerOption = Annotated[
    str | None, typer.Option(help="Address of a running Dask scheduler, such as tcp://host:8786 (default: a local cluster).")
]
WorkersOption = Annotated[
    int | None,
    typer.Option(min=0, help="Worker processes of the local cluster (default: all cores); 0 runs without Dask, in this process."),
]


SetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        metavar="SECTION.KEY=VALUE",
        help="Override a field of the file, validated as the file is (repeatable), e.g. --set simulation.Ts=1e-4 --set sensor.seed=3.",
    ),
]


def overrides(given: list[str] | None) -> tuple[Override, ...]:
    """The `--set` options as overrides of the file's fields."""
    return as_overrides(given or [])


def parse_numbers(option: str, text: str) -> list[float]:
    """A comma-separated list of numbers, e.g. "0.1,1,3"."""
    try:
        return [float(item) for item in text.split(",")]
    except ValueError:
        raise ConfigurationError(f"{option} must be a comma-separated list of numbers, e.g. 0.1,1,3; got {text!r}") from None

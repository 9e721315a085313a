"""The `fotsm` command line: the app with every command registered."""

from __future__ import annotations

from fotsm.cli import compare as compare
from fotsm.cli import discretization as discretization
from fotsm.cli import export_c as export_c
from fotsm.cli import export_fmu as export_fmu
from fotsm.cli import listing as listing
from fotsm.cli import pil as pil
from fotsm.cli import reproduce as reproduce
from fotsm.cli import robustness as robustness
from fotsm.cli import run as run
from fotsm.cli import sweep as sweep
from fotsm.cli import tune as tune
from fotsm.cli.app import app
from fotsm.cli.errors import run_command_line


def main() -> None:
    """Entry point of the `fotsm` command."""
    run_command_line(app)

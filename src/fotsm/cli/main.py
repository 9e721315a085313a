"""The `fotsm` command line: the app with every command registered."""

from __future__ import annotations

from fotsm.cli import compare as compare  # noqa: F401  (registers its command)
from fotsm.cli import export_c as export_c  # noqa: F401  (registers its command)
from fotsm.cli import reproduce as reproduce  # noqa: F401  (registers its command)
from fotsm.cli import robustness as robustness  # noqa: F401  (registers its command)
from fotsm.cli import run as run  # noqa: F401  (registers its command)
from fotsm.cli import sweep as sweep  # noqa: F401  (registers its command)
from fotsm.cli import tune as tune  # noqa: F401  (registers its command)
from fotsm.cli.app import app
from fotsm.cli.errors import run_command_line


def main() -> None:
    """Entry point of the `fotsm` command."""
    run_command_line(app)

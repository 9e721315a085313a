"""The `fotsm` command line: the app with every command registered."""

from __future__ import annotations

from . import compare as compare  # noqa: F401  (registers its command)
from . import reproduce as reproduce  # noqa: F401  (registers its command)
from . import run as run  # noqa: F401  (registers its command)
from . import sweep as sweep  # noqa: F401  (registers its command)
from . import tune as tune  # noqa: F401  (registers its command)
from .app import app
from .errors import run_command_line


def main() -> None:
    """Entry point of the `fotsm` command."""
    run_command_line(app)

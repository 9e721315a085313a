"""How the CLI fails: one line on stderr and exit code 2, for every error the user can cause."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

import typer

from fotsm.errors import FotsmError

USAGE_ERROR = 2


def fail(message: str) -> None:
    """Print `error: message` as one line on stderr and exit with code 2."""
    line = " ".join(str(message).split())
    print(f"error: {line}", file=sys.stderr)
    raise SystemExit(USAGE_ERROR)


def run_command_line(app: Callable[..., Any]) -> None:
    """Run a typer/click app so that usage and input errors print one line and exit 2."""
    try:
        code = app(standalone_mode=False)
    except (typer.Abort, KeyboardInterrupt):
        print("error: interrupted", file=sys.stderr)
        raise SystemExit(130) from None
    except typer.TyperException as error:
        if type(error).__name__ == "NoArgsIsHelpError":  # bare `fotsm`: the help, then exit 2
            print(error.format_message(), file=sys.stderr)
            raise SystemExit(USAGE_ERROR) from None
        fail(error.format_message())
    except FotsmError as error:
        fail(str(error))
    raise SystemExit(code if isinstance(code, int) else 0)

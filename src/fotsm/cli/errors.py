"""How the CLI fails and warns: one line on stderr for every error the user can cause
(`error: ...`, exit code 2) and for every warning fotsm issues (`warning: ...`).

`run_command_line` is the one place: every command registered on the app runs inside it, so
that no command can miss it. User errors are fotsm's own (`FotsmError`), option parsing
(click's usage errors, with the value that was refused), and the operating system's refusals
(`OSError`: a folder or file that cannot be written or read, named with the reason), and a
`MemoryError` that the size check of a run (`fotsm.simulation.memory`) did not foresee.
Anything else is a bug, and keeps its traceback.

A reader that closes the output early (`fotsm reproduce --json | head -1`) is no error: the
command stops where it is, prints nothing and exits with 0 (`CLOSED_OUTPUT`), as ripgrep and
ruff do. A 1 (Python's and click's choice) or a 141 (a C tool killed by SIGPIPE) would fail a
`set -o pipefail` script whose reader stopped because it had what it wanted; a reader that
failed still fails the pipeline with its own status.
"""

from __future__ import annotations

import contextlib
import os
import sys
import warnings
from collections.abc import Callable
from typing import Any, NoReturn, TextIO

import typer
from pydantic import ValidationError

from fotsm.errors import FotsmError, FotsmWarning

USAGE_ERROR = 2
INTERRUPTED = 130
#: The exit status when the reader of stdout has closed it (see the module's docstring).
CLOSED_OUTPUT = 0


def one_line(text: object) -> str:
    """`text` with every run of white space (newlines included) made one space."""
    return " ".join(str(text).split())


def fail(message: str) -> NoReturn:
    """Print `error: message` as one line on stderr and exit with code 2 (2 still when
    stderr is closed: the status is the message that remains)."""
    with contextlib.suppress(BrokenPipeError):
        print(f"error: {one_line(message)}", file=sys.stderr, flush=True)
    raise SystemExit(USAGE_ERROR)


def _shown(value: object) -> str:
    """A refused value as typed: numbers as they are, other text quoted."""
    text = str(value)
    try:
        float(text)
    except ValueError:
        return repr(text)
    return text


def usage_message(error: typer.TyperException) -> str:
    """Click's message of a usage error, with the refused value when click left it out (the
    range and type checks of typer report pydantic's message only)."""
    message = error.format_message()
    cause = error.__cause__
    if isinstance(cause, ValidationError) and cause.errors():
        message += f"; got {_shown(cause.errors()[0]['input'])}"
    return message


def os_error_message(error: OSError) -> str:
    """An operating system's refusal as one line: the path(s) and the reason."""
    paths = [repr(str(p)) for p in (error.filename, error.filename2) if p is not None]
    reason = error.strerror or str(error)
    return f"{' -> '.join(paths)}: {reason}" if paths else reason


def show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """`warnings.showwarning` for the CLI: fotsm's warnings as one `warning: ...` line on
    stderr, without the source path; other warnings as Python shows them."""
    if issubclass(category, FotsmWarning):
        print(f"warning: {one_line(message)}", file=sys.stderr if file is None else file)
    else:
        (sys.stderr if file is None else file).write(warnings.formatwarning(message, category, filename, lineno, line))


def closed_output(error: BaseException) -> bool:
    """Whether `error` is a write to a pipe whose reader has gone, or the exit that click,
    typer or rich raise while handling one (each exits with 1 from inside its `except`)."""
    return isinstance(error, BrokenPipeError) or (
        isinstance(error, SystemExit) and isinstance(error.__context__, BrokenPipeError)
    )


def leave_quietly() -> NoReturn:
    """Exit with `CLOSED_OUTPUT`, stdout pointed at the null device first so that the flush at
    the interpreter's exit writes nowhere rather than raising again (the recipe of Python's
    documentation, "Note on SIGPIPE" of the signal module)."""
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, sys.stdout.fileno())
    os.close(null)
    raise SystemExit(CLOSED_OUTPUT)


def run_command_line(app: Callable[..., Any]) -> None:
    """Run a typer/click app so that usage and input errors print one line and exit 2."""
    with warnings.catch_warnings():
        warnings.showwarning = show_warning
        try:
            code = app(standalone_mode=False)
        except (BrokenPipeError, SystemExit) as error:
            if closed_output(error):
                leave_quietly()
            raise
        except (typer.Abort, KeyboardInterrupt):
            print("error: interrupted", file=sys.stderr)
            raise SystemExit(INTERRUPTED) from None
        except typer.TyperException as error:
            if type(error).__name__ == "NoArgsIsHelpError":  # bare `fotsm`: the help, then exit 2
                print(error.format_message(), file=sys.stderr)
                raise SystemExit(USAGE_ERROR) from None
            fail(usage_message(error))
        except FotsmError as error:
            fail(str(error))
        except OSError as error:
            fail(os_error_message(error))
        except MemoryError as error:  # what the size estimate of a run (simulation.memory) did not foresee
            fail(f"not enough memory{': ' + str(error) if str(error) else ''}")
    if code == INTERRUPTED:  # typer turns Ctrl-C in a command into its exit status 130
        print("error: interrupted", file=sys.stderr)
    raise SystemExit(code if isinstance(code, int) else 0)

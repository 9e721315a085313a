"""The `fotsm` typer application; each command lives in a module of its own.

A command registers itself with `@app.command(...)`, and that is all it needs: every command of
`app` answers `-h` as `--help`, runs inside the CLI's one error path (`fotsm.cli.errors`), and
has its output folder, the parameter `out` (`--out`), checked for writing before it runs, so
that an unwritable folder is one `error: ...` line and not a traceback after the work.
"""

from __future__ import annotations

from typing import Annotated, Any

import typer
from typer.core import TyperCommand, TyperGroup

from fotsm._io import check_writable_folder
from fotsm._version import __version__
from fotsm.cli.progress import say, stderr
from fotsm.kernels.jit import compile_notice

#: The name of the parameter that holds a command's output folder.
OUT_PARAMETER = "out"


def untyped_flags(params: list[Any]) -> list[Any]:
    """`params`, with the flags among them shown without a type in the help."""
    for param in params:
        if getattr(param, "is_flag", False) and param.metavar is None:
            param.metavar = ""
    return params


class CheckedCommand(TyperCommand):
    """A command whose output folder is checked for writing before the command runs, that says
    "compiling ..." on a terminal's stderr when numba takes a while to compile a plant or a
    controller (a first run, of seconds; later runs load them from numba's cache), and whose
    flags show no type in its help (`--json`, not `--json <bool>`: a flag takes no value)."""

    def get_params(self, ctx: typer.Context) -> list[Any]:  # type: ignore[override]
        return untyped_flags(super().get_params(ctx))

    def invoke(self, ctx: typer.Context) -> Any:  # type: ignore[override]
        out = ctx.params.get(OUT_PARAMETER)
        if out is not None:
            check_writable_folder(out)
        if not stderr.is_terminal:  # scripts and logs keep their one-line contracts
            return super().invoke(ctx)
        with compile_notice(_compiling):
            return super().invoke(ctx)


def _compiling(name: str) -> None:
    say(
        f"compiling ... (numba compiles a plant or controller on its first use, here from {name}; later runs load it from its cache)"
    )


class FotsmGroup(TyperGroup):
    """The command group: its flags (`--version`, `--help`) shown without a type too."""

    def get_params(self, ctx: typer.Context) -> list[Any]:  # type: ignore[override]
        return untyped_flags(super().get_params(ctx))


class FotsmApp(typer.Typer):
    """A typer app whose commands are `CheckedCommand`s unless they name another class."""

    def command(self, name: str | None = None, *, cls: type[TyperCommand] | None = None, **options: Any) -> Any:
        return super().command(name, cls=CheckedCommand if cls is None else cls, **options)


app = FotsmApp(
    name="fotsm",
    cls=FotsmGroup,
    help="Full-order terminal sliding mode control with neural-network adaptation.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _print_version(wanted: bool) -> None:
    if wanted:
        typer.echo(f"fotsm {__version__}")
        raise typer.Exit()


@app.callback()
def fotsm_command(
    version: Annotated[
        bool, typer.Option("--version", is_eager=True, callback=_print_version, help="Print the version and exit.")
    ] = False,
) -> None:
    """Full-order terminal sliding mode control with neural-network adaptation."""

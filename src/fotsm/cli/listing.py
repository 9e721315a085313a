"""`fotsm list [WHAT]`: what exists by name (controller kinds, built-in plants, references, an
experiment file's fields and what a sweep varies, distributions), as text or `--json`."""

from __future__ import annotations

import json
from typing import Annotated, Any

import typer

from fotsm.cli.app import app
from fotsm.cli.options import JsonFlag
from fotsm.cli.progress import show
from fotsm.files.listing import DISTRIBUTIONS, LISTS, Record, listing

LISTED_DISTRIBUTIONS = tuple(DISTRIBUTIONS)


@app.command("list")
def list_command(
    what: Annotated[
        str, typer.Argument(help=f"What to list: {', '.join(LISTS)}.", metavar="[" + "|".join(LISTS) + "]", show_default=False)
    ] = "kinds",
    as_json: JsonFlag = False,
) -> None:
    """List what an experiment file can name: controller kinds, built-in plants, references, the fields of a file (with
    their types, defaults and bounds) and what a \\[sweep] varies, or the distributions."""
    records = listing(what)
    if as_json:
        show(json.dumps(records, indent=2, default=str))
        return
    table = None
    for record in records:
        if record.get("table") != table and record.get("table") is not None and what == "fields":
            table = record["table"]
            show(f"# {table}")
        show(_line(what, record))


def _line(what: str, record: Record) -> str:
    """One record as a line (and, for a kind's parameters or a distribution's fields, lines below it)."""
    if what == "kinds":
        needs = f" (needs {', '.join(record['needs'])})" if record["needs"] else ""
        parameters = record["parameters"] or []
        return "\n".join([f"{record['name']}: {record['description']}{needs}", *(f"  {_field(p)}" for p in parameters)])
    if what == "plants":
        named = ", ".join(f"{name} = {value:g}" for name, value in record["parameters"].items()) or "none"
        return f"{record['name']}: {record['description']}; states {', '.join(record['states'])}; inputs {', '.join(record['inputs'])}; parameters {named}"
    if what == "references":
        if record["kind"] == "built-in":
            return f"{record['name']}: built-in, {record['components']} components"
        return f'{record["name"]}: reference = {{kind = "{record["name"]}", {", ".join(f"{f} = ..." for f in record["fields"])}}}'
    if what == "fields" and record["type"] == "distribution":
        return f"{record['name']}: {' | '.join(LISTED_DISTRIBUTIONS)}  {record['description']}"
    if what == "distributions":
        return "\n".join([f"{record['name']}: {record['description']}", *(f"  {_field(f)}" for f in record["fields"])])
    return _field(record)


def _field(record: dict[str, Any]) -> str:
    default = record["default"]
    shown = "" if default is None else " (required)" if default == "required" else f" = {json.dumps(default)}"
    bounds = f", {record['bounds']}" if record.get("bounds") else ""
    unit = f" [{record['unit']}]" if record.get("unit") else ""
    text = record.get("description") or ""
    return f"{record['name']}: {record['type']}{shown}{bounds}{unit}" + (f"  {text}" if text else "")

"""Overrides of an experiment file's fields, `section.key=value` (`--set` on the command line,
`overrides=` in Python), applied to the file's data before it is validated, so that an
overridden value is checked exactly as the file's own would be.

The value is read as a TOML value (`1e-4`, `3`, `true`, `[1, 0]`, `"text"`, an inline table
`{distribution = "uniform", low = -1, high = 1}`); text that is not a TOML value stands for
itself, so `controller.kind=model-free` and `controller.alpha=9/16` need no quotes. A key is
set to the value, whatever it held (a table is replaced whole); the tables on its path are
made when the file has none.
"""

from __future__ import annotations

import copy
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from fotsm.errors import ConfigurationError


@dataclass(frozen=True)
class Override:
    """One field of an experiment file set to a value: its dotted `path`, the `value`, and
    the value as the user typed it (`spelled`, if typed)."""

    path: str
    value: Any
    spelled: str = ""

    @property
    def text(self) -> str:
        """How it was given, for messages: `--set path=value` (typed), or the Python mapping's
        entry `overrides['path'] = value`."""
        if self.spelled:
            return f"--set {self.path}={self.spelled}"
        return f"overrides[{self.path!r}] = {self.value!r}"

    @property
    def keys(self) -> tuple[str, ...]:
        """The path's keys, outermost first."""
        return tuple(self.path.split("."))


def parse_override(text: str) -> Override:
    """`section.key=value` as an `Override` (see the module for how the value is read)."""
    path, equals, raw = text.partition("=")
    path, raw = path.strip(), raw.strip()
    if not equals or not path or not raw:
        raise ConfigurationError(f"--set takes section.key=value, e.g. simulation.Ts=1e-4; got {text!r}")
    try:
        value = tomllib.loads(f"value = {raw}")["value"]
    except tomllib.TOMLDecodeError:
        value = raw
    return checked(path, value, raw)


def checked(path: str, value: Any, spelled: str = "") -> Override:
    """An override of `path` (dotted keys) to `value`, its keys checked for shape."""
    if any(not key or key != key.strip() for key in path.split(".")):
        raise ConfigurationError(f"--set {path}=...: a field is named by dotted keys, e.g. simulation.Ts; got {path!r}")
    return Override(path, value, spelled)


def as_overrides(overrides: Iterable[str] | Mapping[str, Any] | None) -> tuple[Override, ...]:
    """Overrides from command-line texts (`path=value`) or from a mapping {path: value}."""
    if overrides is None:
        return ()
    if isinstance(overrides, Mapping):
        return tuple(checked(str(path), value) for path, value in overrides.items())
    if isinstance(overrides, str):
        raise ConfigurationError(f"overrides must be a list of 'section.key=value' texts or a mapping; got {overrides!r}")
    return tuple(parse_override(text) for text in overrides)


def apply_overrides(document: Mapping[str, Any], overrides: Iterable[Override], keys: Iterable[str]) -> dict[str, Any]:
    """A copy of the file's `document` with every override set, in order; `keys` are the
    top-level keys a file may have (an override of another is refused, naming them)."""
    result = copy.deepcopy(dict(document))
    allowed = tuple(keys)
    for override in overrides:
        first = override.keys[0]
        if first not in allowed:
            raise ConfigurationError(
                f"{override.text}: an experiment file has no {first!r}; its tables and keys: {', '.join(allowed)}"
            )
        table = result
        for depth, key in enumerate(override.keys[:-1]):
            inside = table.setdefault(key, {})
            if not isinstance(inside, dict):
                where = ".".join(override.keys[: depth + 1])
                raise ConfigurationError(f"{override.text}: {where} is a value ({inside!r}), not a table")
            table = inside
        table[override.keys[-1]] = copy.deepcopy(override.value)
    return result


def related(overrides: Iterable[Override], field: str) -> tuple[Override, ...]:
    """The overrides that set `field` (a dotted location of a validation error), a table
    holding it, or a field inside it."""
    return tuple(
        o for o in overrides if not field or o.path == field or field.startswith(o.path + ".") or o.path.startswith(field + ".")
    )

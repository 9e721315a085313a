"""What exists, by name, as plain records (`fotsm list`): the controller kinds, the built-in
plants and their named parameters, the references, an experiment file's fields (with their
types, defaults and bounds) and what a [sweep] can vary, and the distributions.

Every record is read from where the thing is defined: the kinds and their parameters from
`catalog.controllers.KINDS` and each kind's declaration (`controllers.design`: type, default,
unit, description, whether a sweep may vary it), the plants from `catalog.plants`, the
references from `signals`, the fields and distributions from the schema's pydantic models
(`files.experiment_schema`). Nothing is restated here, so nothing here can fall out of date.
"""

from __future__ import annotations

import inspect
import types
import typing
from collections.abc import Callable
from typing import Any

from pydantic import BaseModel
from pydantic.fields import FieldInfo

from fotsm.catalog.controllers import KINDS, ControllerKind
from fotsm.catalog.plants import BUILTIN_PLANTS
from fotsm.errors import ConfigurationError
from fotsm.files.experiment_schema import ControllerTable, ExperimentConfig, Grid, Normal, Uniform
from fotsm.signals import REFERENCE_KINDS, REFERENCES
from fotsm.systems.base import parameter_columns

Record = dict[str, Any]
DISTRIBUTIONS: dict[str, type[BaseModel]] = {"uniform": Uniform, "normal": Normal, "grid": Grid}
#: Where a [sweep] varies something, and what it may vary there.
SWEEPABLE = {
    "sweep.system.x0": "the initial state (one distribution per component, or one for all)",
    "sweep.system.parameters.NAME": "a named parameter of [system.parameters], or of a built-in plant (fotsm list plants)",
    "sweep.controller.NAME": "a numeric parameter of the [controller] that keeps the law's size (gains, exponents, poles)",
    "sweep.network.NAME": "a numeric [network] field that keeps the network's size (width, node_range)",
    "sweep.sensor.NAME": "a [sensor] field (fotsm list fields)",
    "sweep.actuator.NAME": "an [actuator] field (fotsm list fields)",
}


def kind_parameters(kind: ControllerKind) -> list[Record]:
    """The plain parameters of `kind` as its declaration states them: name, the type a file
    gives (`Python object` for one only Python can give), default, unit, description, and
    whether a sweep or a tune may vary it (`runtime`)."""
    return [
        {
            "name": plain.name,
            "type": "Python object" if plain.annotation is None else _type_name(plain.annotation),
            "default": "required" if plain.name in kind.required_names else plain.default,
            "bounds": None,
            "unit": plain.unit or None,
            "description": plain.description,
            "runtime": plain.runtime,
        }
        for plain in kind.parameters
    ]


def kinds() -> list[Record]:
    """Every controller kind: its name, what it is, what it must know of the plant, its parameters."""
    return [
        {"name": kind.name, "description": kind.description, "needs": list(kind.needs), "parameters": kind_parameters(kind)}
        for kind in KINDS
    ]


def plants() -> list[Record]:
    """Every built-in plant: its states, inputs and named parameters with their nominal values."""
    records = []
    for name, build in BUILTIN_PLANTS.items():
        plant = build()
        values = {key: float(plant.params[entries[0]]) for key, entries in parameter_columns(plant).items()}
        records.append(
            {
                "name": name,
                "description": getattr(plant, "name", name),
                "states": list(plant.state_names),
                "inputs": list(plant.input_names),
                "parameters": values,
            }
        )
    return records


def references() -> list[Record]:
    """The references by name, and the kinds a mapping can give with their fields."""
    named = [{"name": name, "kind": "built-in", "components": build().size, "fields": None} for name, build in REFERENCES.items()]
    kinds_ = [
        {"name": name, "kind": "mapping", "components": None, "fields": _arguments(build)}
        for name, build in REFERENCE_KINDS.items()
    ]
    return named + kinds_


def fields() -> list[Record]:
    """Every field of an experiment file, table by table (its type, default, bounds, and its
    table's description), and the addresses a [sweep] can vary."""
    records = _fields("", ExperimentConfig)
    table = "[sweep.*]: what a sweep varies, each given a distribution (fotsm list distributions)"
    records += [
        {"name": address, "type": "distribution", "default": None, "bounds": None, "table": table, "description": what}
        for address, what in SWEEPABLE.items()
    ]
    return records


def _fields(prefix: str, model: type[BaseModel]) -> list[Record]:
    """The fields of a table and of the tables inside it (`NAME` for a table's own keys); the
    distributions of [sweep] are `SWEEPABLE`'s."""
    records: list[Record] = []
    for name, info in model.model_fields.items():
        inner, keyed = _model_of(info)
        if inner in DISTRIBUTIONS.values():
            continue
        path = f"{prefix}{name}"
        if inner is not None and issubclass(inner, ControllerTable):
            records += _controller_fields(path)
        elif inner is None:
            records.append(_field(path, info, model))
        else:
            records += _fields(f"{path}.NAME." if keyed else f"{path}.", inner)
    return records


def _controller_fields(path: str) -> list[Record]:
    """[controller]: its `kind`, then the kind's own parameters (each kind's table is its own:
    `fotsm list kinds` shows them)."""
    table = _first_line(ControllerTable.__doc__)
    kinds_ = " | ".join(repr(kind.name) for kind in KINDS)
    return [
        {"name": f"{path}.kind", "type": kinds_, "default": "required", "bounds": None, "table": table},
        {
            "name": f"{path}.NAME",
            "type": "a parameter of the kind (fotsm list kinds)",
            "default": None,
            "bounds": None,
            "table": table,
        },
    ]


def distributions() -> list[Record]:
    """The distributions of a [sweep], with their fields."""
    return [
        {
            "name": name,
            "description": _first_line(model.__doc__),
            "fields": [_field(key, info, model) for key, info in model.model_fields.items() if key != "distribution"],
        }
        for name, model in DISTRIBUTIONS.items()
    ]


LISTS: dict[str, Callable[[], list[Record]]] = {
    "kinds": kinds,
    "plants": plants,
    "references": references,
    "fields": fields,
    "distributions": distributions,
}


def listing(what: str) -> list[Record]:
    """The records of `what` (one of `LISTS`)."""
    if what not in LISTS:
        raise ConfigurationError(f"WHAT must be one of {', '.join(LISTS)}; got {what!r}")
    return LISTS[what]()


def _model_of(info: FieldInfo) -> tuple[type[BaseModel] | None, bool]:
    """The table (pydantic model) a field holds, if any, and whether it holds one per key (a
    mapping of NAME to tables)."""

    def found(annotation: Any, keyed: bool) -> tuple[type[BaseModel] | None, bool]:
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            return annotation, keyed
        if typing.get_origin(annotation) is dict:
            return found(typing.get_args(annotation)[1], True)
        for argument in typing.get_args(annotation):
            model, inner = found(argument, keyed)
            if model is not None:
                return model, inner
        return None, keyed

    return found(info.annotation, False)


def _field(name: str, info: FieldInfo, table: type[BaseModel] | None = None) -> Record:
    """A field's record, with the description of its `table`."""
    default = None if info.is_required() else info.get_default(call_default_factory=True)
    if isinstance(default, BaseModel):
        default = default.model_dump(exclude_none=True)
    bounds = [
        f"{symbol} {getattr(item, key)}"
        for item in info.metadata
        for key, symbol in _BOUNDS.items()
        if getattr(item, key, None) is not None
    ]
    return {
        "name": name,
        "type": _type_name(info.annotation),
        "default": "required" if info.is_required() else default,
        "bounds": ", ".join(bounds) or None,
        "table": _first_line(table.__doc__) if table is not None else None,
    }


_BOUNDS = {"gt": ">", "ge": ">=", "lt": "<", "le": "<=", "min_length": "length >=", "max_length": "length <="}


def _type_name(annotation: Any) -> str:
    """A field's type as a file spells it: `float`, `list[float]`, `float | list[float] | None`."""
    origin, arguments = typing.get_origin(annotation), typing.get_args(annotation)
    if origin is typing.Annotated:
        return _type_name(arguments[0])
    if origin in (typing.Union, types.UnionType):
        return " | ".join(dict.fromkeys(_type_name(argument) for argument in arguments))
    if origin is typing.Literal:
        return " | ".join(repr(argument) for argument in arguments)
    if origin is not None:
        return f"{getattr(origin, '__name__', str(origin))}[{', '.join(_type_name(argument) for argument in arguments)}]"
    if annotation is type(None):
        return "None"
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return "table" if annotation not in DISTRIBUTIONS.values() else "distribution"
    return getattr(annotation, "__name__", str(annotation))


def _arguments(build: Callable[..., Any]) -> list[str]:
    return [name for name in inspect.signature(build).parameters if name != "cls"]


def _first_line(text: str | None) -> str:
    return " ".join((text or "").strip().split("\n\n")[0].split())

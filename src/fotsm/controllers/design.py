"""A controller kind's one declaration: its design parameters, as a frozen dataclass.

Each kind declares a `Design` subclass beside its law kernel. A field is declared once, by
`declared`, with its type (the annotation), its default, its check, its unit, a one-line
description with the paper's equation number, and its *form*: how plain values (an
experiment file's `[controller]`, the catalog's keyword arguments) give it. Everything else
is derived from that declaration:

- the controller's constructor takes the design's fields (`DeclaredController`), checks each
  with its own check (`Design.__post_init__`), and packs the law from the checked design;
- `config` (the constructor's keyword arguments) is the design's fields, so `replace` and
  controller files follow it;
- the catalog's allowed and required names are the forms' plain names (`Design.plain`), and
  the catalog builds a controller from them (`Design.values_from_plain`);
- the experiment file's `[controller]` schema is generated from the plain names' types;
- sweeps and tunes vary the plain names marked `runtime`: numbers laid into the law's packed
  parameters or initial state, which change no size and compile nothing.

A form is either `AsGiven` (the field under its own name: k_eta, K, ...) or a `Group` of
plain names that make one object (a manifold from alpha and beta or poles, a network from
n_nodes, node_range and width, ...); the shared ones are in `controllers.fields`.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Generic, Self, TypeVar

from fotsm.controllers.base import LawParts, SampledController
from fotsm.errors import ConfigurationError

#: A field without a default: the constructor requires it.
REQUIRED: Any = dataclasses.MISSING
#: What a form's `value` returns when the plain values leave the field at its default.
MISSING: Any = dataclasses.MISSING
#: The metadata key of a field's `Spec`.
SPEC = "fotsm.design"
#: The plain type of a number as a file gives it (an integer stays an integer).
Number = int | float

Check = Callable[[str, Any], object]


@dataclass(frozen=True)
class Plain:
    """One plain name of a kind (a key of `[controller]`): the type a file gives (None: not
    in files, only through Python), what it is, whether it is `runtime` (a sweep or a tune may
    vary it: a number laid into the law's packed rows), whether it is `required`, its unit, the
    `alternative` name that gives the same thing another way (poles for beta), and its
    `default` when not given (None: none, or one that follows from the others)."""

    name: str
    annotation: Any
    description: str
    runtime: bool = False
    required: bool = False
    unit: str = ""
    alternative: str = ""
    default: Any = None


@dataclass(frozen=True)
class Context:
    """What building a design from plain values knows of the plant: the plant, the order the
    design's manifold or surface must have, and what has that order (for messages; None: the
    plant's states)."""

    plant: Any
    order: int
    what: str | None = None


class Form:
    """How plain values give one design field."""

    def plain(self, field: str, spec: Spec) -> tuple[Plain, ...]:
        """The plain names of the field `field`."""
        raise NotImplementedError

    def value(self, field: str, given: dict[str, Any], context: Context) -> Any:
        """The field's value from the plain values `given` (only this form's names, those the
        caller gave), or `MISSING` to leave the field at its default."""
        raise NotImplementedError


@dataclass(frozen=True)
class AsGiven(Form):
    """The field under its own name, as given: `annotation` is the plain type a file gives."""

    annotation: Any
    runtime: bool = True

    def plain(self, field: str, spec: Spec) -> tuple[Plain, ...]:
        default = None if spec.required else spec.default
        return (Plain(field, self.annotation, spec.description, self.runtime, spec.required, spec.unit, default=default),)

    def value(self, field: str, given: dict[str, Any], context: Context) -> Any:
        return given.get(field, MISSING)


@dataclass(frozen=True)
class Group(Form):
    """Several plain names that make one value: `make(given, context)` builds it from those
    given (a `MISSING` result keeps the default). A group that is `first` is built before the
    other fields (what the plant must be, such as the nominal model, is refused before what
    follows from it)."""

    names: tuple[Plain, ...]
    make: Callable[[dict[str, Any], Context], Any]
    first: bool = False

    def plain(self, field: str, spec: Spec) -> tuple[Plain, ...]:
        return self.names

    def value(self, field: str, given: dict[str, Any], context: Context) -> Any:
        return self.make(given, context)


@dataclass(frozen=True)
class Spec:
    """What one design field is: its description (with the paper's equation), its unit, its
    check (`check(name, value)` raises a `ConfigurationError` naming it), its plain form (None:
    given only through Python), and whether the constructor requires it."""

    description: str
    unit: str = ""
    check: Check | None = None
    form: Form | None = None
    required: bool = False
    default: Any = None


def declared(
    description: str,
    *,
    default: Any = REQUIRED,
    check: Check | None = None,
    unit: str = "",
    form: Form | None = None,
    positional: bool = False,
) -> Any:
    """A design field (`dataclasses.field`) with its `Spec`; keyword-only unless `positional`."""
    spec = Spec(description, unit, check, form, required=default is REQUIRED, default=None if default is REQUIRED else default)
    return dataclasses.field(default=default, kw_only=not positional, metadata={SPEC: spec})


def spec_of(field: dataclasses.Field[Any]) -> Spec:
    """The `Spec` of a design field."""
    spec: Spec = field.metadata[SPEC]
    return spec


@dataclass(frozen=True)
class Design:
    """Base of every kind's design: the fields are checked at construction, one by one with
    their own checks, then together (`_check_together`)."""

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            check = spec_of(field).check
            if check is not None:
                check(field.name, getattr(self, field.name))
        self._check_together()

    def _check_together(self) -> None:
        """Refuse values that do not fit each other (none by default)."""

    def _resolve(self, **values: Any) -> None:
        """Set fields whose default follows from the others (a network from the manifold's order)."""
        for name, value in values.items():
            object.__setattr__(self, name, value)

    def config(self) -> dict[str, Any]:
        """The fields by name, in order: the controller's `config`."""
        return {field.name: getattr(self, field.name) for field in dataclasses.fields(self)}

    @classmethod
    def build(cls, owner: str, *args: Any, **values: Any) -> Self:
        """The design of these constructor arguments; a missing, unknown or repeated one is
        refused naming `owner` (the controller) and the fields it takes."""
        try:
            _parsed(cls).signature.bind(*args, **values)
        except TypeError as error:
            taken = ", ".join(field.name for field in dataclasses.fields(cls))
            raise ConfigurationError(f"{owner}: {error}; it takes {taken}") from None
        return cls(*args, **values)

    @classmethod
    @functools.cache
    def plain(cls) -> tuple[Plain, ...]:
        """Every plain name of the design's fields, in order."""
        names = [name for field in dataclasses.fields(cls) for name in _plain_of(field)]
        repeated = sorted({p.name for p in names if [q.name for q in names].count(p.name) > 1})
        if repeated:
            raise TypeError(f"{cls.__name__} declares the plain name(s) {', '.join(repeated)} twice")
        return tuple(names)

    @classmethod
    def context(cls, plant: Any) -> Context:
        """What the plain values of this design need of `plant` (its order: the plant's states)."""
        return Context(plant, int(plant.n_states))

    @classmethod
    def values_from_plain(cls, plain: Mapping[str, Any], plant: Any) -> dict[str, Any]:
        """The design's fields (those its forms give) from plain values for `plant`."""
        context = cls.context(plant)
        values: dict[str, Any] = {}
        for name, form, names in _parsed(cls).forms:
            value = form.value(name, {p.name: plain[p.name] for p in names if p.name in plain}, context)
            if value is not MISSING:
                values[name] = value
        return values


@dataclass(frozen=True)
class _Parsed:
    """What building a design reads of its class, found once per class (sweeps and tunes build
    many controllers): the constructor's signature, and each field with a form, its form and
    its plain names (the forms built `first` first)."""

    signature: inspect.Signature
    forms: tuple[tuple[str, Form, tuple[Plain, ...]], ...]


_PARSED: dict[type, _Parsed] = {}


def _parsed(design: type[Design]) -> _Parsed:
    if design not in _PARSED:
        with_form = [field for field in dataclasses.fields(design) if spec_of(field).form is not None]
        with_form.sort(key=lambda field: not getattr(spec_of(field).form, "first", False))
        forms = tuple((f.name, spec_of(f).form, _plain_of(f)) for f in with_form)
        _PARSED[design] = _Parsed(inspect.signature(design), forms)  # type: ignore[arg-type]
    return _PARSED[design]


def _plain_of(field: dataclasses.Field[Any]) -> tuple[Plain, ...]:
    spec = spec_of(field)
    return () if spec.form is None else spec.form.plain(field.name, spec)


D = TypeVar("D", bound=Design)


class DeclaredController(SampledController, Generic[D]):
    """A controller whose design parameters are one `Design` (its `design_type`).

    The constructor takes the design's fields (positionally where the design says so), checks
    them, and builds the law's parts from the checked design (`_assemble`); `config` is the
    design's fields, so `replace` changes them and checks them again.
    """

    design_type: ClassVar[type[Design]]
    design: D

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "design_type" in vars(cls):
            cls.__signature__ = _parsed(cls.design_type).signature  # type: ignore[attr-defined]

    def __init__(self, *args: Any, **values: Any) -> None:
        design: D = self.design_type.build(type(self).__name__, *args, **values)  # type: ignore[assignment]
        self.design = design
        parts, n_states = self._assemble(design)
        config = design.config()
        super().__init__(Ts=config["Ts"], n_states=n_states, parts=parts, config=config)

    def _assemble(self, design: D) -> tuple[LawParts, int]:
        """The law's parts and the plant's number of states for the checked `design`."""
        raise NotImplementedError

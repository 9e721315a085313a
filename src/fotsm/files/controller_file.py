"""Controller files: a controller's tuned parameters and its learned state, restored exactly.

A file (JSON, written atomically) holds the controller's class, its design parameters (the
constructor's keyword arguments: gains, manifold, network layout, derivative estimator,
initial values), the packed law parameters built from them, and its state: the derivative
memory, the integrator or filter, the network's weights W. `load_controller` rebuilds the
controller from the parameters, checks that it packs the very same law parameters, sets the
state, and checks that the rebuilt controller gives, at a few probe samples, the outputs saved
with the file (to 1e-12). The restored controller then continues exactly where the saved
one stopped, in this process or another.

Each type of design parameter has one `Codec` in the table `CODECS` (its type, its tag, an
encode and a decode function): a parameter is written as `{"type": tag, ...fields}`, and
numbers, strings, None and lists as themselves. The file reads the controller only through
its public `config` and `state`.

Model functions (the model-based law's f and b) cannot be written to a file in general (a
lambda, a closure, a compiled function). The file records their names and the controller's
outputs at the probe samples; at load they must be given again (`load_controller(path, f=...,
b=...)`), and a function other than the saved one is refused because the probes differ.
Functions defined in fotsm itself (the paper's plants) are found by their names. A number
given for f or b is a parameter like any other and needs nothing at load.

Joint-space controllers (Remark 7) save their references (signals) and, for the model-based
one, its nominal manipulator model, as numbers like the rest.

A file that is truncated, edited (its checksum no longer matches), of a newer format version,
of another controller class, or whose state does not fit (another network size) is refused
with a `ControllerFileError` that says which.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import json
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from fractions import Fraction
from numbers import Integral, Real
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from fotsm import _io
from fotsm._validation import path_like
from fotsm.controllers.anti_windup import AntiWindup
from fotsm.controllers.base import SampledController
from fotsm.controllers.derivative import BackwardDifference, FilteredDifference, LevantDifferentiator
from fotsm.errors import ControllerFileError, FotsmError
from fotsm.manifold.surface import FOTSMManifold
from fotsm.networks.rbf import RBFNetwork
from fotsm.signals import Signal, SignalVector
from fotsm.systems.manipulator import Link, PlanarManipulator

Controller = TypeVar("Controller", bound=SampledController)

FORMAT = "fotsm controller"
FORMAT_VERSION = 1
FIELDS = ("class", "config", "law", "state_names", "state", "probes")
#: Parameters added after format version 1 and their defaults, written only when set to another
#: value: a controller at the defaults is written as before, and an older file (which lacks
#: them) loads with the defaults.
WRITTEN_WHEN_SET: dict[str, Any] = {"anti_windup": None, "discretization": "explicit", "nominal_b": None}
#: Sample times and measured states at which the saved outputs are checked at load.
PROBE_TIMES = (0.0, 0.37, 1.9)
PROBE_RELATIVE_TOLERANCE = 1e-12


def save_controller(controller: SampledController, path: str | os.PathLike[str]) -> None:
    """Write `controller` (its parameters and its current state) to `path`, atomically."""
    if not isinstance(controller, SampledController):
        raise ControllerFileError(f"only a fotsm SampledController can be saved; got {controller!r}")
    path_like("path", path)
    config = _encoded_config(controller)
    parts = controller.law_parts()
    body = {
        "format": FORMAT,
        "version": FORMAT_VERSION,
        "class": _class_name(type(controller)),
        "config": config,
        "law": {
            "params": parts.params.tolist(),
            "prepare_params": parts.prepare_params.tolist(),
            "initial_state": parts.initial_state.tolist(),
        },
        "state_names": list(controller.state_names),
        "state": controller.state.tolist(),
        "probes": _probes(controller, controller.state),
    }
    document = {**body, "checksum": _checksum(body)}
    _io.write_text(path, _readable_json(document) + "\n")


def load_controller(
    path: str | os.PathLike[str],
    expected: type[Controller] = SampledController,  # type: ignore[assignment]
    **functions: Callable[..., float],
) -> Controller:
    """The controller saved in `path`, in its saved state.

    A file that holds no `expected` (a subclass of it) is refused; model functions are given by
    name (`f=..., b=...`) where the file records one that it cannot hold.
    """
    if not (isinstance(expected, type) and issubclass(expected, SampledController)):
        raise ControllerFileError(f"expected must be a SampledController class; got {expected!r}")
    document = read_controller_file(path)
    kind = _controller_class(document["class"], path)
    if not issubclass(kind, expected):
        raise ControllerFileError(f"{path} holds a {kind.__name__}, not a {expected.__name__}")
    unused = set(functions) - set(_required_functions(document))
    if unused:
        asked = ", ".join(sorted(_required_functions(document))) or "none"
        raise ControllerFileError(
            f"{path}: no model function {', '.join(sorted(unused))} to give for this controller; it asks for: {asked}"
        )
    config = {key: _decode(value, Decoding(key, functions, path)) for key, value in document["config"].items()}
    try:
        controller = kind(**config)
    except FotsmError as error:
        raise ControllerFileError(f"{path}: the saved parameters do not build a {kind.__name__}: {error}") from None
    _restore(controller, document, path)
    return controller


def load_controller_state(controller: SampledController, path: str | os.PathLike[str]) -> None:
    """Set `controller`'s state to the one saved in `path`, which must hold a controller of
    the same class, state layout (network size) and parameters."""
    _restore(controller, read_controller_file(path), path)


def read_controller_file(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The checked contents of a controller file (format, version, checksum, fields)."""
    try:
        text = Path(path_like("path", path)).read_text(encoding="utf-8")
    except OSError as error:
        raise ControllerFileError(f"cannot read the controller file {path}: {error.strerror}") from None
    try:
        document = json.loads(text)
    except json.JSONDecodeError as error:
        raise ControllerFileError(
            f"{path} is not a complete controller file (truncated, or not JSON: {error.msg}, line {error.lineno})"
        ) from None
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise ControllerFileError(f'{path} is not a fotsm controller file (no "format": "{FORMAT}")')
    version = document.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise ControllerFileError(f"{path}: format version must be a whole number >= 1; got {version!r}")
    if version > FORMAT_VERSION:
        raise ControllerFileError(
            f"{path} has format version {version}, written by a newer fotsm; this one reads version "
            f"{FORMAT_VERSION}: upgrade fotsm"
        )
    missing = [field for field in FIELDS if field not in document]
    if missing:
        raise ControllerFileError(f"{path}: the controller file lacks {', '.join(missing)}")
    body = {key: value for key, value in document.items() if key != "checksum"}
    if document.get("checksum") != _checksum(body):
        raise ControllerFileError(f"{path}: the checksum does not match the contents: the file was edited or corrupted")
    return document


def _restore(controller: SampledController, document: dict[str, Any], path: object) -> None:
    """Check that the file fits `controller`, then set its state and verify the probes."""
    saved_class = document["class"]
    if _class_name(type(controller)) != saved_class:
        raise ControllerFileError(f"{path} holds a {saved_class.rsplit('.', 1)[-1]}, not a {type(controller).__name__}")
    saved_names, names = tuple(document["state_names"]), controller.state_names
    if saved_names != names:
        raise ControllerFileError(
            f"{path}: the saved state ({_describe_names(saved_names)}) does not fit this controller's "
            f"({_describe_names(names)}); was it built with another network size?"
        )
    parts = controller.law_parts()
    law = document["law"]
    for field, own in (
        ("params", parts.params),
        ("prepare_params", parts.prepare_params),
        ("initial_state", parts.initial_state),
    ):
        if not np.array_equal(np.array(law[field], dtype=np.float64), own):
            raise ControllerFileError(
                f"{path}: the saved controller has other parameters than this one ({_differences(controller, document)})"
            )
    state = np.array(document["state"], dtype=np.float64)
    for probe in document["probes"]:
        _check_probe(controller, state, probe, path)
    controller.state = state


def _encoded_config(controller: SampledController) -> dict[str, Any]:
    """The design parameters as JSON (`_encode`), without the unset ones of `WRITTEN_WHEN_SET`."""
    return {
        key: _encode(key, value, controller)
        for key, value in controller.config.items()
        if not (key in WRITTEN_WHEN_SET and value == WRITTEN_WHEN_SET[key])
    }


def _probes(controller: SampledController, state: np.ndarray) -> list[dict[str, Any]]:
    """The controller's outputs from `state` at the probe samples (or the error it raised)."""
    return [_probe(controller, state, t, x) for t, x in _probe_points(controller.n_states)]


def _probe_points(n_states: int) -> Iterator[tuple[float, np.ndarray]]:
    """Fixed sample times and states spread over [-0.9, 0.9]^n, the same in every process."""
    for j, t in enumerate(PROBE_TIMES):
        yield t, 0.9 * np.sin(1.0 + j + 2.3 * np.arange(n_states))


def _probe(controller: SampledController, state: np.ndarray, t: float, x: np.ndarray) -> dict[str, Any]:
    try:
        sample = controller.evaluate(t, x, state)
    except FotsmError as error:
        return {"t": t, "x": x.tolist(), "error": type(error).__name__}
    return {"t": t, "x": x.tolist(), "u": sample.u.tolist(), "state": sample.state.tolist()}


def _check_probe(controller: SampledController, state: np.ndarray, saved: dict[str, Any], path: object) -> None:
    """Refuse a controller that does not answer a probe sample as the saved one did."""
    t, x = float(saved["t"]), np.array(saved["x"], dtype=np.float64)
    now = _probe(controller, state, t, x)
    same = now.get("error") == saved.get("error") and all(
        np.allclose(now[key], saved[key], rtol=PROBE_RELATIVE_TOLERANCE, atol=PROBE_RELATIVE_TOLERANCE, equal_nan=True)
        for key in ("u", "state")
        if key in saved and key in now
    )
    if same:
        return
    functions = _function_parameters(controller)
    culprit = (
        f"the model function(s) {', '.join(functions)} differ from the saved ones"
        if functions
        else "the law differs from the one that saved the file (another fotsm version?)"
    )
    raise ControllerFileError(
        f"{path}: at the probe sample t = {t:g}, x = {x.tolist()} this controller gives "
        f"{now.get('u', now.get('error'))} and the saved one gave {saved.get('u', saved.get('error'))}: {culprit}"
    )


def _function_parameters(controller: SampledController) -> list[str]:
    """The names of the controller's parameters that are functions (f, b of a model)."""
    return [key for key, value in controller.config.items() if _is_function(value)]


def _differences(controller: SampledController, document: dict[str, Any]) -> str:
    """The design parameters whose saved values differ from the controller's, for messages."""
    saved = document["config"]
    own = _encoded_config(controller)
    changed = [key for key in sorted(set(saved) | set(own)) if saved.get(key) != own.get(key)]
    if not changed:
        return "the packed law parameters differ: was the file written by another fotsm version?"
    return "; ".join(f"{key}: {_short(saved.get(key))} in the file, {_short(own.get(key))} here" for key in changed)


@dataclass(frozen=True)
class Decoding:
    """What decoding a parameter needs besides its JSON: its name, the model functions given at
    load, and the file (for messages)."""

    key: str
    functions: dict[str, Any]
    path: object


Encode = Callable[[Any, Callable[[Any], Any]], dict[str, Any]]
Decode = Callable[[dict[str, Any], Callable[[Any], Any], Decoding], Any]


@dataclass(frozen=True)
class Codec:
    """How one type of design parameter is written (`{"type": tag, ...fields}`) and read back.

    `encode(value, encode_part)` gives the fields; `decode(fields, decode_part, decoding)` the
    value; the `*_part` functions handle nested parameters (a signal vector's signals)."""

    kind: type
    tag: str
    encode: Encode
    decode: Decode


def _encode_manifold(value: FOTSMManifold, part: Callable[[Any], Any]) -> dict[str, Any]:
    exponents = {"alpha": str(value.alpha)} if value.alpha is not None else {"alphas": [str(a) for a in value.exponents]}
    regularised = {} if value.regularization is None else {"regularization": value.regularization}
    return {"beta": value.beta.tolist(), **exponents, **regularised}


def _decode_manifold(fields: dict[str, Any], part: Callable[[Any], Any], decoding: Decoding) -> FOTSMManifold:
    width = fields.get("regularization")
    if "alpha" in fields:
        return FOTSMManifold(fields["beta"], Fraction(fields["alpha"]), check_alpha=False, regularization=width)
    return FOTSMManifold(fields["beta"], alphas=[Fraction(a) for a in fields["alphas"]], check_alpha=False, regularization=width)


def _dataclass_codec(kind: type, tag: str) -> Codec:
    """A frozen dataclass of numbers (or tuples of numbers, written as lists), written as its fields."""
    return Codec(
        kind,
        tag,
        lambda value, part: dataclasses.asdict(value),
        lambda fields, part, decoding: kind(**{name: tuple(v) if isinstance(v, list) else v for name, v in fields.items()}),
    )


def _decode_function(fields: dict[str, Any], part: Callable[[Any], Any], decoding: Decoding) -> Any:
    return _model_function(decoding.key, fields["name"], decoding.functions, decoding.path)


#: Every type of design parameter a file holds besides numbers, strings, None and lists.
CODECS: tuple[Codec, ...] = (
    Codec(
        Fraction,
        "fraction",
        lambda value, part: {"value": str(value)},
        lambda fields, part, decoding: Fraction(fields["value"]),
    ),
    Codec(FOTSMManifold, "manifold", _encode_manifold, _decode_manifold),
    Codec(
        RBFNetwork,
        "rbf network",
        lambda value, part: {"centres": value.centres.tolist(), "widths": value.widths.tolist()},
        lambda fields, part, decoding: RBFNetwork(fields["centres"], fields["widths"]),
    ),
    _dataclass_codec(BackwardDifference, "BackwardDifference"),
    _dataclass_codec(FilteredDifference, "FilteredDifference"),
    _dataclass_codec(LevantDifferentiator, "LevantDifferentiator"),
    _dataclass_codec(AntiWindup, "AntiWindup"),
    Codec(
        Signal,
        "signal",
        lambda value, part: {"terms": [list(term) for term in value.terms]},
        lambda fields, part, decoding: Signal(tuple(tuple(term) for term in fields["terms"])),
    ),
    Codec(
        SignalVector,
        "signal vector",
        lambda value, part: {"components": [part(c) for c in value.components]},
        lambda fields, part, decoding: SignalVector([part(c) for c in fields["components"]]),
    ),
    _dataclass_codec(Link, "link"),
    Codec(
        PlanarManipulator,
        "planar manipulator",
        lambda value, part: {name: part(entry) for name, entry in value.config.items()},
        lambda fields, part, decoding: PlanarManipulator(**{name: part(entry) for name, entry in fields.items()}),
    ),
)
BY_TYPE = {codec.kind: codec for codec in CODECS}
BY_TAG = {codec.tag: codec for codec in CODECS}
FUNCTION = "function"
HOLDS = "numbers, arrays, fractions, manifolds, RBF networks, derivative estimators, signals, manipulators and functions"


def _codec_of(value: Any) -> Codec | None:
    """The codec of `value`'s type or of the nearest base class that has one."""
    return next((BY_TYPE[kind] for kind in type(value).__mro__ if kind in BY_TYPE), None)


def _encode(key: str, value: Any, controller: SampledController) -> Any:
    """A design parameter as JSON: a plain value, `{"type": tag, ...}` by `CODECS`, a function
    by its name, or a list of these."""

    def part(entry: Any) -> Any:
        return _encode(key, entry, controller)

    codec = _codec_of(value)
    if codec is not None:
        return {"type": codec.tag, **codec.encode(value, part)}
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, Integral | Real):
        return int(value) if isinstance(value, Integral) else float(value)
    if _is_function(value):
        return {"type": FUNCTION, "name": _function_name(value)}
    if isinstance(value, np.ndarray | list | tuple):
        return [part(entry) for entry in value]
    raise ControllerFileError(
        f"cannot save {type(controller).__name__}: its parameter {key!r} is a {type(value).__name__}, which a "
        f"controller file cannot hold (it holds {HOLDS})"
    )


def _decode(value: Any, decoding: Decoding) -> Any:
    """The design parameter that `_encode` wrote."""

    def part(entry: Any) -> Any:
        return _decode(entry, decoding)

    if isinstance(value, list):
        return [part(entry) for entry in value]
    if not isinstance(value, dict):
        return value
    tag = value.get("type")
    fields = {name: entry for name, entry in value.items() if name != "type"}
    if tag == FUNCTION:
        return _decode_function(fields, part, decoding)
    if tag not in BY_TAG:
        raise ControllerFileError(f"{decoding.path}: the parameter {decoding.key!r} has an unknown type {tag!r}")
    return BY_TAG[tag].decode(fields, part, decoding)


def _required_functions(document: dict[str, Any]) -> dict[str, str]:
    """{parameter: function name} of the file's parameters that are functions."""
    config = document["config"].items()
    return {key: value["name"] for key, value in config if isinstance(value, dict) and value.get("type") == FUNCTION}


def _model_function(key: str, name: str, functions: dict[str, Any], path: object) -> Any:
    """The function `key` given at load, or fotsm's own function `name`."""
    if key in functions:
        return functions[key]
    found = _fotsm_attribute(name)
    if found is not None:
        return found
    raise ControllerFileError(
        f"{path}: the controller was saved with {key} = {name}, a function, which a file cannot hold: "
        f"give it again, load_controller(path, {key}=...)"
    )


def _controller_class(name: str, path: object) -> type[SampledController]:
    """The SampledController subclass called `name` (module.qualname) among those imported."""
    _fotsm_attribute(name)  # imports the module of one of fotsm's own controllers
    for kind in _subclasses(SampledController):
        if _class_name(kind) == name:
            return kind
    raise ControllerFileError(
        f"{path} holds a {name}, which is not an imported SampledController: import the module that defines it first"
    )


def _fotsm_attribute(name: str) -> Any:
    """The object called `name` (module.attribute) in fotsm's own modules, or None: files are
    trusted to name fotsm's modules only, never to import anything else."""
    module, _, attribute = name.rpartition(".")
    if module.split(".")[0] != "fotsm" or not attribute.isidentifier():
        return None
    try:
        return getattr(importlib.import_module(module), attribute, None)
    except ImportError:
        return None


def _subclasses(kind: type[SampledController]) -> Iterator[type[SampledController]]:
    """Every subclass of `kind`, at any depth."""
    for subclass in kind.__subclasses__():
        yield subclass
        yield from _subclasses(subclass)


def _class_name(kind: type) -> str:
    return f"{kind.__module__}.{kind.__qualname__}"


def _is_function(value: object) -> bool:
    return callable(value) and not isinstance(value, type)


def _function_name(function: Any) -> str:
    """module.qualname of a function (of the Python function behind a numba dispatcher)."""
    source = getattr(function, "py_func", function)
    return f"{getattr(source, '__module__', '?')}.{getattr(source, '__qualname__', type(source).__name__)}"


def _readable_json(value: Any, indent: str = "") -> str:
    """JSON with one key a line and each list of numbers (or row of a matrix) on one line."""
    inner = indent + "  "
    if isinstance(value, dict) and value:
        items = (f"{inner}{json.dumps(key)}: {_readable_json(entry, inner)}" for key, entry in value.items())
        return "{\n" + ",\n".join(items) + f"\n{indent}}}"
    if isinstance(value, list) and any(isinstance(entry, dict | list) for entry in value):
        rows = (inner + _readable_json(entry, inner) for entry in value)
        return "[\n" + ",\n".join(rows) + f"\n{indent}]"
    return json.dumps(value)


def _checksum(body: dict[str, Any]) -> str:
    canonical = json.dumps(body, sort_keys=True, separators=(",", ":"))
    return "sha256:" + hashlib.sha256(canonical.encode("utf-8")).hexdigest()


def _describe_names(names: tuple[str, ...]) -> str:
    shown = ", ".join(names) if len(names) <= 6 else f"{', '.join(names[:4])}, ..., {names[-1]}"
    return f"{len(names)} entries: {shown}"


def _short(value: Any) -> str:
    text = json.dumps(value)
    return text if len(text) <= 60 else text[:57] + "..."

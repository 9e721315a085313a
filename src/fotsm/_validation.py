"""Checks of user input that raise `ConfigurationError` naming the value and what is allowed."""

from __future__ import annotations

import dataclasses
import inspect
import math
from collections.abc import Iterable, Sequence
from numbers import Real
from typing import Any, Self

import numpy as np

from fotsm.errors import ConfigurationError


def check_changes(what: str, changes: Iterable[str], allowed: Iterable[str]) -> None:
    """Refuse names in `changes` that are not `allowed` fields of `what` (for `replace`)."""
    known = set(allowed)
    unknown = set(changes) - known
    if unknown:
        raise ConfigurationError(f"unknown {what} field(s) {', '.join(sorted(unknown))}; allowed: {', '.join(sorted(known))}")


class Replaceable:
    """`replace(**changes)`: a copy of a frozen dataclass with some fields changed, checked again
    by its constructor; the one "copy with changes" of fotsm (as in dataclasses and python-control)."""

    def replace(self, **changes: Any) -> Self:
        """A copy with the fields in `changes` changed."""
        fields = [field.name for field in dataclasses.fields(self) if field.init]  # type: ignore[arg-type]
        check_changes(type(self).__name__, changes, fields)
        return dataclasses.replace(self, **changes)  # type: ignore[type-var]


def format_array(values: object) -> str:
    """An array on one line, for error messages."""
    return np.array2string(np.asarray(values), precision=6, separator=", ", threshold=20, max_line_width=10**6)


def _describe(value: object) -> str:
    return format_array(value) if isinstance(value, np.ndarray) else repr(value)


def real_number(name: str, value: object) -> float:
    """`value` as a finite float, or an error that names `name`."""
    if isinstance(value, bool) or not isinstance(value, Real | np.floating | np.integer):
        raise ConfigurationError(f"{name} must be a real number; got {_describe(value)}")
    number = float(value)
    if not math.isfinite(number):
        raise ConfigurationError(f"{name} must be finite; got {number}")
    return number


def positive(name: str, value: object) -> float:
    """`value` as a float > 0."""
    number = real_number(name, value)
    if number <= 0.0:
        raise ConfigurationError(f"{name} must be > 0; got {number:g}")
    return number


def non_negative(name: str, value: object) -> float:
    """`value` as a float >= 0."""
    number = real_number(name, value)
    if number < 0.0:
        raise ConfigurationError(f"{name} must be >= 0; got {number:g}")
    return number


def positive_int(name: str, value: object, minimum: int = 1) -> int:
    """`value` as an int >= `minimum`."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ConfigurationError(f"{name} must be an integer >= {minimum}; got {_describe(value)}")
    if int(value) < minimum:
        raise ConfigurationError(f"{name} must be an integer >= {minimum}; got {int(value)}")
    return int(value)


#: numpy's kinds of real numbers (signed and unsigned integers, floats): what a kernel's float64
#: input may be given as, besides Python numbers such as fractions (booleans, complex numbers
#: and strings are not real numbers here).
REAL_KINDS = "iuf"


def _real_array(name: str, value: object, what: str) -> np.ndarray:
    """`value` as a float64 array, or an error naming `name` when it does not hold real numbers."""
    try:
        given = np.asarray(value)
        numbers = given.dtype.kind in REAL_KINDS or (
            given.dtype.kind == "O" and all(isinstance(v, Real) and not isinstance(v, bool) for v in given.flat)
        )
        if not numbers:
            raise TypeError
        return np.array(given, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigurationError(f"{name} must be {what} of real numbers; got {_describe(value)}") from None


def float_array(name: str, value: object, shape: tuple[int, ...], what: str = "") -> np.ndarray:
    """`value` as a C-contiguous float64 array of `shape`, for a compiled kernel that reads
    and writes exactly that many entries; an error naming `name`, the shape allowed (`what`
    says what its entries are) and the one given otherwise (a number stands for a vector of
    one). Non-finite entries are allowed:
    the kernels report them. A float64 array already so is returned as it is (no copy)."""
    if isinstance(value, np.ndarray) and value.dtype == np.float64 and value.shape == shape:
        return np.ascontiguousarray(value)  # itself when contiguous: nothing allocated
    explained = f" ({what})" if what else ""
    array = _real_array(name, value, f"an array of shape {shape}{explained}")
    if array.ndim == 0 and shape == (1,):  # one number for a vector of one
        array = array.reshape(shape)
    if array.shape != shape:
        got = "a scalar" if array.ndim == 0 else f"shape {array.shape}"
        raise ConfigurationError(f"{name} must have shape {shape}{explained}; got {got}: {_describe(value)}")
    return np.ascontiguousarray(array)


def signal_rows(name: str, values: object, n_samples: int | None = None) -> np.ndarray:
    """The samples of one signal (N,) or several (N, n) as a C-contiguous float64 (N, n)
    matrix of N >= 1 rows (`n_samples` of them when given, the sample times'), for the
    metrics' kernels; an error naming `name` otherwise. Non-finite entries are allowed."""
    array = _real_array(name, values, "an array (samples, or samples x signals)")
    if array.ndim not in (1, 2) or array.shape[0] == 0 or (array.ndim == 2 and array.shape[1] == 0):
        raise ConfigurationError(
            f"{name} must have one row per sample, of one or more signals (shape (N,) or (N, n), N >= 1); got shape {array.shape}"
        )
    if n_samples is not None and array.shape[0] != n_samples:
        raise ConfigurationError(f"{name} must have one row per sample time ({n_samples}); got {array.shape[0]} rows")
    return np.ascontiguousarray(array.reshape(array.shape[0], -1))


def matrix_rows(name: str, values: object, width: int) -> np.ndarray:
    """A vector of `width` numbers or a matrix of such rows (at least one), as a C-contiguous
    float64 matrix of rows (a kernel reads row j of it, or its only row, for trajectory j)."""
    array = np.atleast_2d(_real_array(name, values, f"rows of {width} numbers"))
    if array.ndim != 2 or array.shape[1] != width or array.shape[0] == 0:
        raise ConfigurationError(f"{name} must have rows of {width} numbers; got shape {array.shape}")
    return np.ascontiguousarray(array)


def vector(name: str, value: object, size: int | None = None) -> np.ndarray:
    """`value` as a finite, C-contiguous float64 vector (of length `size` when given)."""
    array = _real_array(name, value, "a sequence")
    if array.ndim != 1:
        shape = "a scalar" if array.ndim == 0 else f"shape {array.shape}"
        expected = f"{size} numbers" if size is not None else "a flat sequence of numbers"
        raise ConfigurationError(f"{name} must be {expected}; got {shape}: {_describe(value)}")
    if size is not None and array.size != size:
        raise ConfigurationError(f"{name} must have {size} entries; got {array.size}: {_describe(array)}")
    if array.size == 0:
        raise ConfigurationError(f"{name} must not be empty")
    if not np.all(np.isfinite(array)):
        raise ConfigurationError(f"{name} must be finite; got {_describe(array)}")
    return np.ascontiguousarray(array)


def one_of(name: str, value: object, allowed: Sequence[str]) -> str:
    """`value` if it is one of `allowed`."""
    if value not in allowed:
        raise ConfigurationError(f"{name} must be one of {', '.join(map(repr, allowed))}; got {value!r}")
    return str(value)


def protocol_members(protocol: type) -> tuple[str, ...]:
    """The public members a `typing.Protocol` declares: its annotated attributes, methods and
    properties, in the order written."""
    annotated = [name for name in getattr(protocol, "__annotations__", {}) if not name.startswith("_")]
    defined = [
        name
        for name, member in vars(protocol).items()
        if not name.startswith("_") and (inspect.isfunction(member) or isinstance(member, property))
    ]
    return tuple(dict.fromkeys([*annotated, *defined]))


def require_members(what: str, value: object, protocol: type) -> None:
    """Refuse `value` unless it has every member of `protocol`, naming the first one missing:
    "{what} (it has no 'rhs'); got ..."."""
    for name in protocol_members(protocol):
        if not hasattr(value, name):
            raise ConfigurationError(f"{what} (it has no {name!r}); got {_describe(value)}")

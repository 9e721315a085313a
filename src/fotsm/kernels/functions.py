"""Scalar functions of time and state given by the user: f, d, b of Eq. (1), a model's f and b.

A function is called as `f(t, x)` (python-control's order); one whose two parameters are
named `x, t` is called as `f(x, t)`, the paper's notation. A number stands for a constant.
Each is compiled by numba when it can be; otherwise it stays a Python function, and whatever
uses it runs on the Python engine (with a `PerformanceWarning` that says why).
"""

from __future__ import annotations

import functools
import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass
from numbers import Real
from typing import Any

import numpy as np

from fotsm._validation import format_array
from fotsm.errors import ConfigurationError
from fotsm.kernels.jit import (
    SCALAR_SIGNATURE,
    SWAPPED_SCALAR_SIGNATURE,
    is_compiled,
    try_compile,
)

ScalarLike = float | int | Callable[..., float]


@dataclass(frozen=True, eq=False)
class ScalarFunction:
    """`name(t, x) -> float`; `call` is a numba dispatcher when `compiled` is true."""

    name: str
    source: object
    call: Callable[[float, np.ndarray], float]
    compiled: bool

    def __call__(self, t: float, x: np.ndarray) -> float:
        return self.call(t, x)

    def evaluate_checked(self, t: float, x: np.ndarray) -> float:
        """The value at (t, x), or a `ConfigurationError` saying what went wrong there."""
        where = f"at t = {t:g}, x = {format_array(x)}"
        try:
            value = self.call(t, x)
        except Exception as error:
            raise ConfigurationError(f"{self.name}(t, x) raised {type(error).__name__} {where}: {error}") from None
        if isinstance(value, bool) or not isinstance(value, Real | np.floating | np.integer):
            raise ConfigurationError(f"{self.name}(t, x) must return a real number; got {value!r} {where}")
        if not math.isfinite(float(value)):
            raise ConfigurationError(f"{self.name}(t, x) returned {float(value)} {where}")
        return float(value)


def scalar_function(name: str, value: ScalarLike) -> ScalarFunction:
    """Wrap a number or a callable of (t, x) as a `ScalarFunction` (memoised per value)."""
    try:
        return _cached_scalar_function(name, value)
    except TypeError:  # an unhashable callable
        return _make_scalar_function(name, value)


@functools.lru_cache(maxsize=512)
def _cached_scalar_function(name: str, value: ScalarLike) -> ScalarFunction:
    return _make_scalar_function(name, value)


def _make_scalar_function(name: str, value: ScalarLike) -> ScalarFunction:
    if isinstance(value, Real | np.floating | np.integer) and not isinstance(value, bool):
        constant = float(value)
        if not math.isfinite(constant):
            raise ConfigurationError(f"{name} must be finite; got {constant}")
        return ScalarFunction(name, value, _constant_kernel(constant), True)
    if isinstance(value, ScalarFunction):  # a plant's own part (`plant.f`), given as a model
        return ScalarFunction(name, value.source, value.call, value.compiled)
    if not callable(value):
        raise ConfigurationError(f"{name} must be a number or a function of (t, x); got {value!r}")
    if not _takes_state_first(name, value):
        call = try_compile(value, SCALAR_SIGNATURE, f"{name}(t, x)")
        return ScalarFunction(name, value, call, is_compiled(call))
    inner = try_compile(value, SWAPPED_SCALAR_SIGNATURE, f"{name}(x, t)")
    if not is_compiled(inner):
        return ScalarFunction(name, value, lambda t, x: value(x, t), False)
    return ScalarFunction(name, value, try_compile(_swap_arguments(inner), SCALAR_SIGNATURE, name, glue=True), True)


@functools.lru_cache(maxsize=256)
def _constant_kernel(constant: float) -> Any:
    def constant_function(t: float, x: np.ndarray) -> float:
        return constant

    return try_compile(constant_function, SCALAR_SIGNATURE, "a constant", glue=True)


def _swap_arguments(compiled_xt: Any) -> Callable[[float, np.ndarray], float]:
    def swapped(t: float, x: np.ndarray) -> float:
        return compiled_xt(x, t)

    return swapped


def _takes_state_first(name: str, function: Callable[..., float]) -> bool:
    """Whether `function` names its two parameters (x, t); refuse it if it cannot take two."""
    target = getattr(function, "py_func", function)
    try:
        parameters = list(inspect.signature(target).parameters.values())
    except (TypeError, ValueError):  # a builtin without a signature: trust (t, x)
        return False
    positional = [p for p in parameters if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    required = [p for p in positional if p.default is p.empty]
    if not any(p.kind == p.VAR_POSITIONAL for p in parameters) and (len(positional) < 2 or len(required) > 2):
        raise ConfigurationError(f"{name} must be a function of (t, x); got one of {len(positional)} positional argument(s)")
    return [p.name for p in positional[:2]] == ["x", "t"]

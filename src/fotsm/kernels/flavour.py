"""The fast flavour of a compiled kernel: the same source, compiled with fast primitives in.

A few kernels have a fast version beside them in their own module, one that computes the same
mathematics in fewer transcendental calls and differs from the exact one in the last bits
(`kernels.power.sig_power_fast`, `networks.rbf.gaussian_features_fast`); each says so with
`@fast_version_of(exact)`. `fast_twin(kernel)` compiles the very same Python code as `kernel`
(its `py_func.__code__`) with other globals: every kernel it calls that has a fast version is
replaced by it, and every kernel it calls that reaches one, directly or through the kernels it
calls in turn, by that kernel's twin. A kernel that reaches none is its own twin. So a control
law and its fast twin are one implementation: the twin is a flavour of the build, not a copy.

The exact kernels stay as they are: `simulate()`, `step()` and C export use them; the batch
kernel may call twins. numba's on-disk cache keys a compiled function by its qualified name
and its bytecode, not by its globals nor by its compiler options: each twin is therefore named
`<qualname>__fast` (`FAST_SUFFIX`), so that the cache keeps exact and fast code apart. As for
every kernel, the cache checks only the time stamp of the caller's own source file: after
editing a fast primitive, delete the `*.nbi`/`*.nbc` files under `src/`.
"""

from __future__ import annotations

import types as pytypes
from collections.abc import Callable
from typing import Any, cast

from numba import jit
from numba.core.caching import NullCache
from numba.extending import is_jitted

#: The suffix of a twin's `__qualname__`, which keeps its entries of numba's on-disk cache apart.
FAST_SUFFIX = "__fast"

#: exact kernel -> its fast version, filled by `fast_version_of` where the primitives live.
_FAST_VERSIONS: dict[int, tuple[Any, Any]] = {}
#: kernel -> its twin, memoised (the kernel is kept beside its twin, so its id stays its own).
_TWINS: dict[int, tuple[Any, Any]] = {}


def fast_version_of(exact: Any) -> Callable[[Any], Any]:
    """Register the decorated kernel as the fast version of the kernel `exact`: it takes the
    same arguments, computes the same function and differs in rounding only."""

    def register(fast: Any) -> Any:
        _FAST_VERSIONS[id(exact)] = (exact, fast)
        _TWINS[id(fast)] = (fast, fast)  # it may call `exact` itself, which stays exact there
        return fast

    return register


def fast_twin(kernel: Any) -> Any:
    """The fast flavour of the numba dispatcher `kernel`, memoised: compiled from the same
    source with every fast primitive it reaches swapped in, or `kernel` itself when it reaches
    none (or is not compiled: a law numba could not compile stays as it is). A control law's
    twin compiles for `LAW_SIGNATURE` like the law, so the batch kernel can take it as a
    `LAW_TYPE` argument."""
    key = id(kernel)
    if key not in _TWINS:
        _TWINS[key] = (kernel, kernel)  # meanwhile: a kernel that calls itself keeps that call
        _TWINS[key] = (kernel, _make_twin(kernel))
    return _TWINS[key][1]


def _make_twin(kernel: Any) -> Any:
    if id(kernel) in _FAST_VERSIONS:
        return _FAST_VERSIONS[id(kernel)][1]
    if not is_jitted(kernel):
        return kernel
    source = cast(pytypes.FunctionType, kernel.py_func)
    swapped = {name: twin for name, callee in _kernels_called(source) if (twin := fast_twin(callee)) is not callee}
    if not swapped:
        return kernel
    function = pytypes.FunctionType(
        source.__code__, {**source.__globals__, **swapped}, source.__name__, source.__defaults__, source.__closure__
    )
    function.__qualname__ = source.__qualname__ + FAST_SUFFIX
    function.__doc__ = source.__doc__
    function.__kwdefaults__ = source.__kwdefaults__
    dispatcher = cast(Any, kernel)
    cached = not isinstance(dispatcher._cache, NullCache)  # numba's private record of cache=True
    return jit(cache=cached, **dispatcher.targetoptions)(function)


def _kernels_called(source: pytypes.FunctionType) -> list[tuple[str, Any]]:
    """(name, dispatcher) of the kernels that `source`'s code names among its globals (as
    `kernels.jit.interpreted` finds them)."""
    called = []
    for name in dict.fromkeys(source.__code__.co_names):
        value: Any = source.__globals__.get(name)
        if is_jitted(value):
            called.append((name, value))
    return called

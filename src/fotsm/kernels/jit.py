"""The numba options of every kernel, in one place, and the compiled-function signatures.

Kernels are pure `@kernel` functions over float64 arrays. They compile lazily, on first call,
and are cached on disk (`cache=True`), so a new process loads them instead of recompiling.
`error_model="numpy"` makes a division by zero give inf (caught by the finiteness checks and
reported) instead of raising from inside compiled code; `nogil=True` lets Dask threads run
kernels side by side.

Functions that the engine receives as arguments (a plant's right-hand side, a controller's
prepare step and law) are typed by the signatures below: the engine is compiled once for these
function types and calls whichever function it is given through a pointer.

Kernels are compiled without numba's reference counting, through numba's private option
`_nrt=False` (see `JIT_OPTIONS`). Two guards surround it: at import, a numba outside the
versions it was tested with (`TESTED_NUMBA`) gives a `NumbaVersionWarning` that says what to do;
and the environment variable `FOTSM_NUMBA_NRT=1` turns reference counting back on everywhere
(numba's defaults; kernels 2-3x slower, and compiled afresh in each process: not cached, so
that code compiled under one setting is never loaded under the other).

The entry points (`compiled`) are called at their compiled entry, without numba's dispatch, and
numba's search for the address of a function passed to them is remembered
(`_remember_addresses`, which wraps numba's private `_get_wrapper_address` and
`_get_jit_address`): a call of the engine costs 0.06 ms instead of 0.5-1.7 ms.
"""

from __future__ import annotations

import contextlib
import functools
import os
import re
import threading
import types as pytypes
import warnings
import weakref
from collections.abc import Callable, Iterator
from typing import Any

import numba
from numba import njit, types
from numba.core import event as numba_event
from numba.core.errors import NumbaExperimentalFeatureWarning
from numba.experimental import function_type
from numba.extending import is_jitted

from fotsm.errors import FotsmWarning, NumbaVersionWarning, PerformanceWarning

#: The environment variable that turns numba's reference counting back on ("1"; "0" or unset: off).
NRT_VARIABLE = "FOTSM_NUMBA_NRT"
#: The oldest and newest (major, minor) numba versions the option `_nrt=False` was tested with.
TESTED_NUMBA = ((0, 59), (0, 68))


def reference_counting(value: str | None) -> bool:
    """Whether `FOTSM_NUMBA_NRT` = `value` asks for reference counting; another value than
    0 or 1 is named in a warning and leaves it off."""
    setting = (value or "0").strip() or "0"
    if setting not in ("0", "1"):
        warnings.warn(f"{NRT_VARIABLE} must be 0 or 1; got {value!r}: reference counting stays off", FotsmWarning, stacklevel=2)
    return setting == "1"


def numba_version_problem(version: str) -> str | None:
    """What to do when numba `version` is outside `TESTED_NUMBA`; None inside it."""
    numbers = tuple(int(part) for part in re.findall(r"\d+", version)[:2])
    (low_major, low_minor), (high_major, high_minor) = TESTED_NUMBA
    if TESTED_NUMBA[0] <= numbers <= TESTED_NUMBA[1]:
        return None
    return (
        f"numba {version} is untested with fotsm (tested: {low_major}.{low_minor} to {high_major}.{high_minor}), whose "
        f"kernels use numba's private option _nrt=False; if they fail to compile or crash, set {NRT_VARIABLE}=1 "
        f"(slower kernels) or install 'numba>={low_major}.{low_minor},<{high_major}.{high_minor + 1}'"
    )


#: The engines take compiled functions as arguments (first-class function types) by design;
#: numba warns at each such compile that the feature is experimental, a line on every first
#: run of a command that its user cannot act on.
warnings.filterwarnings(
    "ignore", message="First-class function type feature is experimental", category=NumbaExperimentalFeatureWarning
)

#: Whether kernels are compiled with numba's reference counting (`FOTSM_NUMBA_NRT=1`).
REFERENCE_COUNTING = reference_counting(os.environ.get(NRT_VARIABLE))
if not REFERENCE_COUNTING and (problem := numba_version_problem(numba.__version__)):
    warnings.warn(problem, NumbaVersionWarning, stacklevel=2)

#: numba's private switch of reference counting, in one place: every kernel, entry point and
#: library closure takes its options from here.
NRT_OPTIONS: dict[str, Any] = {} if REFERENCE_COUNTING else {"_nrt": False}
#: Compiled code never allocates: Python owns every array and passes it in. So it runs
#: without numba's reference counting (`_nrt=False`), which would otherwise cost an atomic
#: increment and decrement for every array view and every array passed to a function
#: argument: it made a control law 2x slower (180 ns against 84 ns per sample) and the
#: engine 3x. User functions, which may allocate, are compiled with the defaults.
JIT_OPTIONS: dict[str, Any] = {"cache": not REFERENCE_COUNTING, "error_model": "numpy", "nogil": True, **NRT_OPTIONS}
#: Kernels are also inlined into their callers at numba-IR level.
KERNEL_OPTIONS: dict[str, Any] = {**JIT_OPTIONS, "inline": "always"}

F8 = types.float64
I8 = types.int64
VECTOR = types.float64[::1]
MATRIX = types.float64[:, ::1]

#: `f(t, x) -> float`: a scalar function of time and state (f, d, b of Eq. 1).
SCALAR_SIGNATURE = F8(F8, VECTOR)
#: `f(x, t) -> float`: the same, in the paper's order of arguments.
SWAPPED_SCALAR_SIGNATURE = F8(VECTOR, F8)
#: `rhs(t, x, u, params, dx)`: a plant's continuous-time right-hand side, written into dx.
RHS_SIGNATURE = types.void(F8, VECTOR, VECTOR, VECTOR, VECTOR)
#: `advance(t, x, u, params, Ts, substeps, stages)`: a plant's state moved in place over one
#: sample, u held; its RK4 steps are compiled around the plant's own rhs (see `systems.base`).
ADVANCE_SIGNATURE = types.void(F8, VECTOR, VECTOR, VECTOR, F8, I8, MATRIX)
#: `prepare(t, x, params, z)`: what a controller knows besides x (its model, its reference),
#: written into z, the input of its law.
PREPARE_SIGNATURE = types.void(F8, VECTOR, VECTOR, VECTOR)
#: `shared_advance(t, X, U, P, first, Ts, substeps, stages, table, running)`: the rows r of a
#: block of states X with running[r] != 0 moved over one sample, each with its input U[r] held
#: and its parameters P[first + r] (P[0] for every row when P has one row): a plant whose rows
#: can share work (a disturbance that depends on time alone, `systems.sinusoidal`) provides it;
#: `table` is its scratch.
SHARED_ADVANCE_SIGNATURE = types.void(F8, MATRIX, MATRIX, MATRIX, I8, F8, I8, MATRIX, VECTOR, VECTOR)
#: `law(t, z, params, state, work, u, log) -> status`: one sample of a discrete control law;
#: it updates `state`, writes u and the logged signals, and returns 0 or an error status.
LAW_SIGNATURE = I8(F8, VECTOR, VECTOR, VECTOR, VECTOR, VECTOR, VECTOR)

RHS_TYPE = types.FunctionType(RHS_SIGNATURE)
ADVANCE_TYPE = types.FunctionType(ADVANCE_SIGNATURE)
PREPARE_TYPE = types.FunctionType(PREPARE_SIGNATURE)
SHARED_ADVANCE_TYPE = types.FunctionType(SHARED_ADVANCE_SIGNATURE)
LAW_TYPE = types.FunctionType(LAW_SIGNATURE)


def kernel(function: Callable[..., Any]) -> Any:
    """Compile `function` with the library's numba options (lazily, cached on disk)."""
    return njit(**KERNEL_OPTIONS)(function)


def compiled(signature: Any) -> Callable[[Callable[..., Any]], Any]:
    """Compile for one explicit `signature`, on first call: for the entry points (engines) that
    take functions as arguments.

    Such kernels must have an explicit signature: numba would otherwise specialise them for
    each function passed in, and could not cache them. They are called from Python only, by
    library code that builds their arguments of exactly the signature's types: the call goes
    straight to the compiled code's entry point, without numba's dispatch (which types every
    argument anew: 0.5 ms per call for a tuple holding a function, the cost of 5,000 samples
    of the engine's loop). `tests/test_loop.py` checks that the library's arguments have the
    signature's types.
    """

    def decorate(function: Callable[..., Any]) -> Callable[..., Any]:
        @functools.cache
        def entry() -> Any:
            with warnings.catch_warnings():  # numba's note that function types in tuples are "experimental"
                warnings.simplefilter("ignore", NumbaExperimentalFeatureWarning)
                dispatcher = njit(signature, **JIT_OPTIONS)(function)
            return next(iter(dispatcher.overloads.values())).entry_point

        @functools.wraps(function)
        def call(*args: Any) -> Any:
            return entry()(*args)

        call.py_func = function  # type: ignore[attr-defined]
        call.signature = signature  # type: ignore[attr-defined]
        return call

    return decorate


def _remember_addresses(look_up: Callable[[Any, Any], int]) -> Callable[[Any, Any], int]:
    """`look_up(function, signature)`, numba's search for the address of a compiled function
    passed where a function type is expected (as a law is to the engine), remembered per
    function and signature: numba repeats the search at every call (0.1 ms per function), and
    its answer never changes while the function lives. Weakly keyed, so a function that goes
    takes its entries with it; a function that cannot be weakly referenced is looked up anew."""
    remembered: weakref.WeakKeyDictionary[Any, dict[int, tuple[Any, int]]] = weakref.WeakKeyDictionary()

    def remembering(function: Any, signature: Any) -> int:
        try:
            table = remembered.setdefault(function, {})
        except TypeError:
            return look_up(function, signature)
        found = table.get(id(signature))  # numba keeps each signature object alive and unique
        if found is None or found[0] is not signature:
            found = table[id(signature)] = (signature, look_up(function, signature))
        return found[1]

    return remembering


for _look_up in ("_get_wrapper_address", "_get_jit_address"):  # numba's private functions, by name
    if hasattr(function_type, _look_up):
        setattr(function_type, _look_up, _remember_addresses(getattr(function_type, _look_up)))


def compile_cached(function: Callable[..., Any], signature: Any) -> Any:
    """Compile a library function that allocates (reference counting on) for one signature,
    cached on disk: for the few callees of compiled code that need scratch of their own, such
    as a manipulator's mass-matrix factor. Call it lazily (it compiles, or loads, at once)."""
    return njit(signature, cache=True, error_model="numpy", nogil=True)(function)


def try_compile(function: Callable[..., Any], signature: Any, what: str, *, glue: bool = False) -> Callable[..., Any]:
    """Return `function` compiled for `signature`, or, if numba cannot, `function` itself.

    A user function that numba cannot compile still works, through the Python engine; the
    warning says why the fast path was refused. Functions made here are not cached on disk:
    they are the user's own closures, compiled once per process.

    `glue` marks the library's own closures around user functions (a model's `prepare`, a
    plant's rhs and sample integrator), which allocate nothing themselves: they are compiled
    without reference counting, so that a call from Python allocates nothing either (numba
    otherwise wraps each array argument in a reference-counted record at every call, 144 bytes
    for a `prepare`), and inlined into their callers (a plant's rhs into the RK4 stages: 27
    against 41 ns per sample of the paper's second-order plant). The user functions they call
    keep the defaults, and may allocate.
    """
    options = {"error_model": "numpy", "inline": "always", **NRT_OPTIONS} if glue else {"error_model": "numpy"}
    dispatcher = function if is_jitted(function) else njit(**options)(function)
    try:
        dispatcher.compile(signature)
    except Exception as error:  # numba raises many kinds; any of them means "not compilable"
        warnings.warn(
            f"{what} could not be compiled by numba ({_first_reason(error)}); the Python engine runs it, about 100x slower",
            PerformanceWarning,
            stacklevel=3,
        )
        return function.py_func if is_jitted(function) else function
    return dispatcher


def _first_reason(error: Exception) -> str:
    """The informative line of a numba error: not its "Failed in ... pipeline" header."""
    lines = [re.sub(r"\x1b\[[0-9;]*m", "", line).strip() for line in str(error).splitlines()]
    useful = [line for line in lines if line and not line.startswith(("Failed in", "During:"))]
    return useful[0] if useful else type(error).__name__


def is_compiled(function: object) -> bool:
    """Whether `function` is a numba dispatcher that compiled code can call."""
    return callable(function) and is_jitted(function)


def interpreted(function: Any, _memo: dict[int, Any] | None = None) -> Callable[..., Any]:
    """The pure-Python twin of a kernel: the same code, with the kernels it calls as twins too.

    Compiled code cannot call a Python function, so when a user's function does not compile the
    engine runs as its twin. It is the very same source, interpreted: not a second
    implementation. Kernels passed in as arguments (a compiled law) stay compiled.
    """
    source = getattr(function, "py_func", None)
    if source is None:
        return function
    memo = {} if _memo is None else _memo
    key = id(function)
    if key in memo:
        return memo[key]
    namespace = dict(source.__globals__)
    twin = pytypes.FunctionType(source.__code__, namespace, source.__name__, source.__defaults__, source.__closure__)
    memo[key] = twin
    for name in source.__code__.co_names:
        value = namespace.get(name)
        if hasattr(value, "py_func"):
            namespace[name] = interpreted(value, memo)
    return twin


class _SlowCompile(numba_event.Listener):
    """Calls `callback(name)` once, when numba has been compiling for `delay` seconds (not a
    cache load, nor the quick compile of a small closure)."""

    def __init__(self, callback: Callable[[str], None], delay: float) -> None:
        self.callback, self.delay = callback, delay
        self.depth, self.told = 0, False
        self.timer: threading.Timer | None = None
        self.lock = threading.Lock()

    def on_start(self, event: Any) -> None:
        with self.lock:
            self.depth += 1
            if self.depth == 1 and not self.told:
                name = getattr(event.data["dispatcher"], "__qualname__", "a kernel")
                timer = threading.Timer(self.delay, self._tell, (name,))
                timer.daemon = True
                timer.start()
                self.timer = timer

    def on_end(self, event: Any) -> None:
        with self.lock:
            self.depth -= 1
            if self.depth == 0 and self.timer is not None:
                self.timer.cancel()
                self.timer = None

    def _tell(self, name: str) -> None:
        with self.lock:
            if self.told or self.timer is None:
                return
            self.told = True
        self.callback(name)

    def close(self) -> None:
        with self.lock:
            if self.timer is not None:
                self.timer.cancel()


@contextlib.contextmanager
def compile_notice(notify: Callable[[str], None], delay: float = 0.5) -> Iterator[None]:
    """Within the block, `notify(name)` is called once, when numba has been compiling for
    `delay` seconds (`name`: the outermost function being compiled). A function loaded from
    numba's on-disk cache does not compile, so the notice comes on the slow first run of a
    plant or a controller, as it starts, and not on later runs."""
    listener = _SlowCompile(notify, delay)
    numba_event.register("numba:compile", listener)
    try:
        yield
    finally:
        numba_event.unregister("numba:compile", listener)
        listener.close()

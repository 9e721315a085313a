"""A closed loop generated as C for one experiment, from its one source: the loop kernel transpiled.

`GeneratedLoop` hands `fotsm.transpile` a loop kernel itself (the batch kernel
`batch.batch_loop`, or the engine's `closed_loop` that `simulate()` runs) with the very
arguments numba's kernel gets, and compiles what comes out once: every kernel
it reaches (the plant's RK4 stages and rhs, or its block integrator sharing the disturbance;
the law and its prepare step; the sensor and the actuator; the online metrics and the status
checks) is translated with numba's semantics, so that a row is numba's row bit for bit. What
numba's kernel reads at run time, the C has fixed where it can:

- the functions (plant, law, prepare) are bound: the C calls them directly, and the compiler
  inlines them into one loop;
- the block width, the state, input and scratch sizes are static, Ts and the substeps constants;
- the parameter matrices (plant, law, prepare, sensor, actuator) have known contents: an entry
  that a branch, a size or a count reads (the order, the number of nodes, the estimator, whether
  a loop model is on) is baked into the C. They are given as *rows alike*
  (`fotsm.transpile.array(alike=True)`): the first row's entries are known, and an entry is
  baked only when every row has the same value there (the engine's one row, always). The gains and plant parameters that a
  sweep or a tuning study varies stay run-time rows: no row compiles.

The loop's arguments are the groups of `fotsm.simulation.loop` (tuples, given to the
transpiler as `group`s); which item of them is which is the loop's `Layout` (`BATCH`,
`ENGINE`), by path. A generated loop serves
every later call whose parameters have its baked values (`GeneratedLoop.fits`);
`compile_library` keeps the library on disk under the hash of the source, the compiler and the
flags, so a new process compiles nothing. cffi releases the GIL during the call, so that
threads (a sweep's) run batches side by side.

Flags: `EXACT_FLAGS` (-O2 with contraction off, as numba compiles: bit-identical rows).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from fotsm.errors import ConfigurationError
from fotsm.transpile import Argument, Program, array, function, group, scalar
from fotsm.transpile.kinds import Kind
from fotsm.transpile.library import STRICT_FLOATS, Entry, Library, ToolchainMissing, compile_library, host_compiler
from fotsm.transpile.precision import DOUBLE

#: Where a loop runs: numba's compiled kernel, the kernel generated as C for the experiment, or
#: C where a compiler is found and the loop can be generated, else numba.
LOOPS = ("numba", "c", "auto")
#: The flags of the exact loop: no fast-math, no contraction (numba's floats, bit for bit).
EXACT_FLAGS = ("-std=c99", "-O2", "-march=native", *STRICT_FLOATS)


#: Where an item sits in a loop kernel's arguments: the argument's position, then the item's
#: position in each group (`fotsm.simulation.loop` describes the groups).
Path = tuple[int, ...]


@dataclass(frozen=True)
class Layout:
    """What the items of a loop kernel's grouped arguments are, by path: the parameter matrices
    of rows alike whose contents the C may bake (by name), the arrays whose first extent is a
    run-time size (a row per trajectory, a row per sample), and the scalars fixed in the C."""

    parameters: dict[str, Path]
    run_time_rows: frozenset[Path]
    constants: frozenset[Path] = frozenset({(3, 1), (3, 2)})  # the clock's Ts and substeps


#: The parameter matrices of the loop's groups (plant, controller, models).
PARAMETERS: dict[str, Path] = {
    "plant_params": (0, 0),
    "prepare_params": (1, 2),
    "law_params": (1, 4),
    "sensor_params": (2, 0),
    "actuator_params": (2, 1),
}
#: `batch.batch_loop`: a row per trajectory (or one row for all) of the parameters, the initial
#: states and their keys, and of the tallies and metrics.
BATCH = Layout(PARAMETERS, frozenset({*PARAMETERS.values(), (0, 1), (1, 5), (2, 2), (5, 0), (5, 5)}))
#: `engine.closed_loop`: one trajectory, its stored arrays a row per sample.
ENGINE = Layout(PARAMETERS, frozenset({(5, 0), (5, 1), (5, 2), (5, 3)}))


def compiler_available() -> bool:
    """Whether a C compiler is on this machine (the generated loop needs one)."""
    try:
        host_compiler()
    except ToolchainMissing:
        return False
    return True


def constant_columns(matrix: np.ndarray) -> frozenset[int]:
    """The columns of `matrix` whose rows all hold the same float (bit for bit)."""
    bits = matrix.view(np.uint64)
    return frozenset(int(i) for i in np.flatnonzero(np.all(bits == bits[0], axis=0)))


def item(values: Sequence[Any], path: Path) -> Any:
    """The item of the loop's arguments `values` at `path`."""
    value: Any = values
    for index in path:
        value = value[index]
    return value


def leaves(values: Sequence[Any], path: Path = ()) -> list[tuple[Path, Any]]:
    """(path, value) of every item of `values` that is not a tuple, in order."""
    found: list[tuple[Path, Any]] = []
    for index, value in enumerate(values):
        if isinstance(value, tuple):
            found.extend(leaves(value, (*path, index)))
        else:
            found.append(((*path, index), value))
    return found


def loop_argument(layout: Layout, path: Path, value: Any) -> Argument:
    """The transpiler's argument for the item `value` at `path` of a loop of `layout` (see the
    module); a tuple is a `group` of its items'."""
    if isinstance(value, tuple):
        return group(*(loop_argument(layout, (*path, i), entry) for i, entry in enumerate(value)))
    if callable(value):
        return function(value)
    if isinstance(value, bool | np.bool_):
        return scalar(Kind.BOOL, bool(value))
    if isinstance(value, np.ndarray):
        shape: tuple[int | None, ...] = value.shape
        if path in layout.run_time_rows:
            shape = (None, *value.shape[1:])
        names = [name for name, where in layout.parameters.items() if where == path]
        if names:
            return array(shape, value[0], bakeable=constant_columns(value), name=names[0], alike=True)
        return array(shape, kind=Kind.INT64 if value.dtype == np.int64 else Kind.REAL)
    if isinstance(value, int | np.integer):
        return scalar(Kind.INT, int(value)) if path in layout.constants else scalar(Kind.INT)
    return scalar(Kind.REAL, float(value)) if path in layout.constants else scalar(Kind.REAL)


def loop_arguments(layout: Layout, values: Sequence[Any]) -> list[Argument]:
    """The transpiler's arguments for a loop of `layout` called with `values`."""
    return [loop_argument(layout, (i,), value) for i, value in enumerate(values)]


@dataclass(frozen=True)
class Timing:
    """How long the generation took (wall seconds): transpiling, and compiling (0 when the
    library came from the disk cache)."""

    transpile: float
    compile: float


class GeneratedLoop:
    """The loop kernel `loop` (of `layout`) generated as C for the arguments `values` of one
    call (see the module); calling it with the arguments of another call that `fits` runs the C
    on them."""

    def __init__(self, loop: object, layout: Layout, values: Sequence[Any], flags: Sequence[str] = EXACT_FLAGS) -> None:
        started = time.perf_counter()
        program = Program(DOUBLE, "fotsm")
        self.layout = layout
        root = program.root(loop, loop_arguments(layout, values), "fotsm_loop")
        program.build()
        text = program.text()
        entry = Entry(program, root, "fotsm_loop_entry")
        source = "#include <math.h>\n#include <stddef.h>\n#include <stdint.h>\n" + text + entry.text
        transpiled = time.perf_counter()
        self.library: Library = compile_library(source, flags)
        self.timing = Timing(transpiled - started, time.perf_counter() - transpiled if self.library.built else 0.0)
        self.source, self.entry, self.flags = source, entry, tuple(flags)
        self.function = self.library.function(entry)
        self.signature = shape_signature(layout, values)
        self.functions = tuple(value for _, value in leaves(values) if callable(value))  # their ids key the loop
        #: (path of the parameter matrix, column, value) of every entry fixed in the C
        self.baked = tuple((layout.parameters[name], column, value) for name, column, value in program.baked_entries())

    def fits(self, values: Sequence[Any]) -> bool:
        """Whether this C runs `loop(*values)`: the same functions, sizes and constants, and
        every row with the baked values."""
        if shape_signature(self.layout, values) != self.signature:
            return False
        return all(
            bool(np.all(item(values, path)[:, column].view(np.uint64) == np.float64(value).view(np.uint64)))
            for path, column, value in self.baked
        )

    def __call__(self, *values: Any) -> Any:
        """loop(*values), in C (the GIL released): its result."""
        ffi = self.library.ffi
        outputs = self.entry.outputs(ffi)
        result = self.function(*self.entry.arguments(ffi, values), *outputs)
        return tuple(cell[0] for cell in outputs) if outputs else result


def shape_signature(layout: Layout, values: Sequence[Any]) -> tuple[object, ...]:
    """What a generated loop is fixed for, of the loop's arguments: the functions, the
    flags, the static sizes and the constant scalars."""
    signature: list[object] = []
    for path, value in leaves(values):
        if callable(value):
            signature.append(("f", id(getattr(value, "py_func", value)), id(value)))
        elif isinstance(value, bool | np.bool_):
            signature.append(("b", bool(value)))
        elif isinstance(value, np.ndarray):
            shape = value.shape[1:] if path in layout.run_time_rows else value.shape
            signature.append(("a", shape, value.dtype.str))
        elif path in layout.constants:
            signature.append(("c", np.float64(value).tobytes()))
        else:
            signature.append(("s",))
    return tuple(signature)


#: The loops generated in this process, by (kernel, flags, `shape_signature`): every
#: `BatchRun` of the same experiment (a sweep's thread each builds its own) shares them.
_GENERATED: dict[tuple[object, ...], list[GeneratedLoop]] = {}
_GENERATING = threading.Lock()


class GeneratedLoops:
    """The generated loops of a `BatchRun`, one per set of baked values its batches needed
    (shared in the process). With a `fallback` (numba's kernel), a loop that cannot be
    generated (a kernel outside the subset, no compiler) runs the fallback instead, and `note`
    says why, in one line."""

    def __init__(self, loop: object, layout: Layout, flags: Sequence[str] = EXACT_FLAGS, fallback: Any = None) -> None:
        self.loop, self.layout, self.flags, self.fallback = loop, layout, tuple(flags), fallback
        self.loops: list[GeneratedLoop] = []
        self.note = ""

    def __call__(self, *values: Any) -> Any:
        if self.note:
            return self.fallback(*values)
        generated = self.find(values)
        if generated is None:
            with _GENERATING:
                generated = self.find(values) or self.generate(values)
        return self.fallback(*values) if generated is None else generated(*values)

    def find(self, values: Sequence[Any]) -> GeneratedLoop | None:
        """A loop generated before (by this run, or another in the process) that runs `values`."""
        for generated in self.loops:
            if generated.fits(values):
                return generated
        key = (id(self.loop), self.flags, shape_signature(self.layout, values))
        for generated in _GENERATED.get(key, ()):
            if generated.fits(values):
                self.loops.append(generated)
                return generated
        return None

    def generate(self, values: Sequence[Any]) -> GeneratedLoop | None:
        """The loop for `values`, generated and compiled; None (with the `note`) when it cannot
        be and there is a fallback."""
        try:
            generated = GeneratedLoop(self.loop, self.layout, values, self.flags)
        except ConfigurationError as error:
            if self.fallback is None:
                raise ConfigurationError(f"the loop cannot be generated as C: {error}") from None
            self.note = f"runs on numba, not as generated C: {str(error).splitlines()[0]}"
            return None
        _GENERATED.setdefault((id(self.loop), self.flags, generated.signature), []).append(generated)
        self.loops.append(generated)
        return generated

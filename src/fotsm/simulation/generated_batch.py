"""The batch kernel generated as C for one experiment, from its one source: `batch_loop` transpiled.

`GeneratedBatch` hands `fotsm.transpile` the batch kernel itself (`batch.batch_loop`) with the
very arguments `BatchRun.execute` gives numba, and compiles what comes out once: every kernel
it reaches (the plant's RK4 stages and rhs, or its block integrator sharing the disturbance;
the law and its prepare step; the sensor and the actuator; the online metrics and the status
checks) is translated with numba's semantics, so that a row is numba's row bit for bit. What
numba's kernel reads at run time, the C has fixed where it can:

- the functions (plant, law, prepare) are bound: the C calls them directly, and the compiler
  inlines them into one loop;
- the block width, the state, input and scratch sizes are static, Ts and the substeps constants;
- the parameter matrices (plant, law, prepare, sensor, actuator) are given as *rows alike*
  (`fotsm.transpile.array(alike=True)`): the first row's entries are known, and an entry that
  a branch, a size or a count reads (the order, the number of nodes, the estimator, whether a
  loop model is on) is baked into the C when every row has the same value there. The gains and
  plant parameters that a sweep or a tuning study varies stay run-time rows: no row compiles.

A generated loop serves every later batch whose rows have its baked values (`GeneratedBatch.fits`);
`compile_library` keeps the library on disk under the hash of the source, the compiler and the
flags, so a new process compiles nothing. cffi releases the GIL during the call, so that
threads (a sweep's) run batches side by side.

Flags: `EXACT_FLAGS` (-O2 with contraction off, as numba compiles: bit-identical rows).
"""

from __future__ import annotations

import inspect
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from fotsm.errors import ConfigurationError
from fotsm.transpile import Argument, Program, array, function, scalar
from fotsm.transpile.kinds import Kind
from fotsm.transpile.library import STRICT_FLOATS, Entry, Library, ToolchainMissing, compile_library, host_compiler
from fotsm.transpile.precision import DOUBLE

#: The flags of the exact loop: no fast-math, no contraction (numba's floats, bit for bit).
EXACT_FLAGS = ("-std=c99", "-O2", "-march=native", *STRICT_FLOATS)
#: The parameters of `batch_loop` that are parameter matrices, a row per trajectory or one row
#: for all: their rows are alike, and the columns constant over the rows may be baked.
ROW_MATRICES = ("plant_params", "prepare_params", "law_params", "sensor_params", "actuator_params")
#: The parameters with a row per trajectory (their number of rows is a run-time size).
PER_TRAJECTORY = frozenset({*ROW_MATRICES, "initial_states", "x0s", "out", "trajectories"})
#: The scalar parameters fixed in the C.
CONSTANT_SCALARS = frozenset({"Ts", "substeps"})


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


def parameter_names(loop: object) -> tuple[str, ...]:
    """The names of the parameters of the kernel `loop`."""
    return tuple(inspect.signature(getattr(loop, "py_func", loop)).parameters)


def loop_arguments(names: Sequence[str], values: Sequence[Any]) -> list[Argument]:
    """The transpiler's arguments for the batch loop, whose parameters are `names`, called with
    `values` (see the module)."""
    arguments: list[Argument] = []
    for name, value in zip(names, values, strict=True):
        if callable(value):
            arguments.append(function(value))
        elif isinstance(value, bool | np.bool_):
            arguments.append(scalar(Kind.BOOL, bool(value)))
        elif isinstance(value, np.ndarray):
            shape: tuple[int | None, ...] = value.shape
            if name in PER_TRAJECTORY:
                shape = (None, *value.shape[1:])
            kind = Kind.INT64 if value.dtype == np.int64 else Kind.REAL
            if name in ROW_MATRICES:
                arguments.append(array(shape, value[0], bakeable=constant_columns(value), name=name, alike=True))
            else:
                arguments.append(array(shape, kind=kind))
        elif isinstance(value, int | np.integer):
            arguments.append(scalar(Kind.INT, int(value)) if name in CONSTANT_SCALARS else scalar(Kind.INT))
        else:
            arguments.append(scalar(Kind.REAL, float(value)) if name in CONSTANT_SCALARS else scalar(Kind.REAL))
    return arguments


@dataclass(frozen=True)
class Timing:
    """How long the generation took (wall seconds): transpiling, and compiling (0 when the
    library came from the disk cache)."""

    transpile: float
    compile: float


class GeneratedBatch:
    """`batch_loop` generated as C for the arguments `values` of one call (see the module);
    calling it with the arguments of another batch that `fits` runs the C on them."""

    def __init__(self, loop: object, values: Sequence[Any], flags: Sequence[str] = EXACT_FLAGS) -> None:
        started = time.perf_counter()
        program = Program(DOUBLE, "fotsm")
        self.names = parameter_names(loop)
        root = program.root(loop, loop_arguments(self.names, values), "fotsm_batch")
        program.build()
        text = program.text()
        entry = Entry(program, root, "fotsm_batch_entry")
        source = "#include <math.h>\n#include <stddef.h>\n#include <stdint.h>\n" + text + entry.text
        transpiled = time.perf_counter()
        self.library: Library = compile_library(source, flags)
        self.timing = Timing(transpiled - started, time.perf_counter() - transpiled if self.library.built else 0.0)
        self.source, self.entry, self.flags = source, entry, tuple(flags)
        self.function = self.library.function(entry)
        self.functions = tuple(value for value in values if callable(value))  # their ids key the loop
        self.signature = shape_signature(self.names, values)
        #: (argument position, column, value) of every entry fixed in the C
        self.baked = tuple((self.names.index(name), column, value) for name, column, value in program.baked_entries())

    def fits(self, values: Sequence[Any]) -> bool:
        """Whether this C runs `batch_loop(*values)`: the same functions, sizes and constants,
        and every row with the baked values."""
        if shape_signature(self.names, values) != self.signature:
            return False
        return all(
            bool(np.all(values[index][:, column].view(np.uint64) == np.float64(value).view(np.uint64)))
            for index, column, value in self.baked
        )

    def __call__(self, *values: Any) -> None:
        """batch_loop(*values), in C (the GIL released)."""
        self.function(*self.entry.arguments(self.library.ffi, values))


def shape_signature(names: Sequence[str], values: Sequence[Any]) -> tuple[object, ...]:
    """What a generated loop is fixed for, of the batch loop's arguments: the functions, the
    flags, the static sizes and the constant scalars."""
    signature: list[object] = []
    for name, value in zip(names, values, strict=True):
        if callable(value):
            signature.append(("f", id(getattr(value, "py_func", value)), id(value)))
        elif isinstance(value, bool | np.bool_):
            signature.append(("b", bool(value)))
        elif isinstance(value, np.ndarray):
            shape = value.shape[1:] if name in PER_TRAJECTORY else value.shape
            signature.append(("a", shape, value.dtype.str))
        elif name in CONSTANT_SCALARS:
            signature.append(("c", np.float64(value).tobytes()))
        else:
            signature.append(("s",))
    return tuple(signature)


#: The loops generated in this process, by (kernel, flags, `shape_signature`): every
#: `BatchRun` of the same experiment (a sweep's thread each builds its own) shares them.
_GENERATED: dict[tuple[object, ...], list[GeneratedBatch]] = {}
_GENERATING = threading.Lock()


class GeneratedLoops:
    """The generated loops of a `BatchRun`, one per set of baked values its batches needed
    (shared in the process). With a `fallback` (numba's kernel), a loop that cannot be
    generated (a kernel outside the subset, no compiler) runs the fallback instead, and `note`
    says why, in one line."""

    def __init__(self, loop: object, flags: Sequence[str] = EXACT_FLAGS, fallback: Any = None) -> None:
        self.loop, self.flags, self.fallback = loop, tuple(flags), fallback
        self.names = parameter_names(loop)
        self.loops: list[GeneratedBatch] = []
        self.note = ""

    def __call__(self, *values: Any) -> None:
        if self.note:
            self.fallback(*values)
            return
        generated = self.find(values)
        if generated is None:
            with _GENERATING:
                generated = self.find(values) or self.generate(values)
        if generated is None:
            self.fallback(*values)
        else:
            generated(*values)

    def find(self, values: Sequence[Any]) -> GeneratedBatch | None:
        """A loop generated before (by this run, or another in the process) that runs `values`."""
        for generated in self.loops:
            if generated.fits(values):
                return generated
        key = (id(self.loop), self.flags, shape_signature(self.names, values))
        for generated in _GENERATED.get(key, ()):
            if generated.fits(values):
                self.loops.append(generated)
                return generated
        return None

    def generate(self, values: Sequence[Any]) -> GeneratedBatch | None:
        """The loop for `values`, generated and compiled; None (with the `note`) when it cannot
        be and there is a fallback."""
        try:
            generated = GeneratedBatch(self.loop, values, self.flags)
        except ConfigurationError as error:
            if self.fallback is None:
                raise ConfigurationError(f"the batch loop cannot be generated as C: {error}") from None
            self.note = f"the batch loop runs on numba, not as generated C: {str(error).splitlines()[0]}"
            return None
        _GENERATED.setdefault((id(self.loop), self.flags, generated.signature), []).append(generated)
        self.loops.append(generated)
        return generated

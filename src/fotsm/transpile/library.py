"""Transpiled C compiled into a shared library with the host's C compiler and called through cffi.

    entry = Entry(program, root)                     # a C entry point of one root, flattened
    library = compile_library(source, flags)         # cached on disk under the hash of it all
    function = library.function(entry)               # a callable that takes numpy arrays

`compile_library` caches the library in `cache_folder()` (`$FOTSM_CACHE_DIR`, else
`~/.cache/fotsm/c`) under the SHA-256 of the source, the compiler (its path and its
`--version`), the flags and the machine, so that a warm start compiles nothing; the library is
written under a temporary name and renamed into place, so that two processes building the same
one do not see half a file. cffi releases the GIL for the time of each call, so that threads run
the C side by side.
"""

from __future__ import annotations

import functools
import hashlib
import os
import platform
import shutil
import subprocess
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fotsm.errors import ConfigurationError
from fotsm.transpile.cir import OutScalar, Pointer, Printer, Scalar
from fotsm.transpile.kinds import C_TYPES, Kind
from fotsm.transpile.program import Program, RootFunction

#: Floating-point contraction (fused multiply-add) off, as numba compiles fotsm's kernels.
STRICT_FLOATS = ("-ffp-contract=off",)
#: numpy's dtype of each C type an entry point takes an array of.
ARRAY_DTYPES = {Kind.REAL: np.float64, Kind.INT64: np.int64, Kind.INT: np.intp}


class ToolchainMissing(ConfigurationError):
    """A compiler or emulator the task needs is not installed."""


def host_compiler() -> str:
    """$CC, else gcc, cc or clang on PATH."""
    for name in (os.environ.get("CC"), "gcc", "cc", "clang"):
        if name and shutil.which(name):
            return str(shutil.which(name))
    raise ToolchainMissing("no C compiler found: install gcc or clang, or set CC")


@functools.cache
def compiler_identity(compiler: str) -> str:
    """The compiler's path and the first line of its `--version` (part of the cache key)."""
    completed = subprocess.run([compiler, "--version"], capture_output=True, text=True, check=False)
    return f"{compiler} {completed.stdout.splitlines()[0] if completed.stdout else ''}"


def cache_folder() -> Path:
    """Where compiled libraries are kept: $FOTSM_CACHE_DIR, else ~/.cache/fotsm/c."""
    configured = os.environ.get("FOTSM_CACHE_DIR")
    return Path(configured) if configured else Path.home() / ".cache" / "fotsm" / "c"


def _machine() -> str:
    """The processor (flags such as -march=native compile for it)."""
    model = ""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as info:
            model = next((line.split(":", 1)[1].strip() for line in info if line.startswith("model name")), "")
    except OSError:
        pass
    return f"{platform.machine()} {model}"


@dataclass(frozen=True)
class Library:
    """A compiled shared library and the cffi handle on it; `built` tells whether this call
    compiled it (False: it came from the cache)."""

    path: Path
    ffi: Any
    lib: Any
    built: bool

    def function(self, entry: Entry) -> Any:
        """The entry point's C function (cffi), declared from `entry`."""
        self.ffi.cdef(entry.declaration.replace("ptrdiff_t", "intptr_t") + ";", override=True)
        return getattr(self.lib, entry.name)


def compile_library(source: str, flags: Sequence[str], declarations: Sequence[str] = ()) -> Library:
    """`source` compiled with the host compiler and `flags` into a shared library (from the
    cache when it is there), opened through cffi with `declarations`."""
    import cffi  # type: ignore[import-untyped]

    compiler = host_compiler()
    key = "\n".join([source, compiler_identity(compiler), " ".join(flags), _machine()])
    digest = hashlib.sha256(key.encode()).hexdigest()[:24]
    folder = cache_folder()
    library = folder / f"fotsm_{digest}.so"
    built = not library.exists()
    if built:
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise ConfigurationError(f"cannot create the cache folder of compiled C {folder}: {error.strerror}") from None
        with tempfile.TemporaryDirectory(dir=folder) as scratch:
            c_file = Path(scratch) / f"fotsm_{digest}.c"
            c_file.write_text(source, encoding="utf-8")
            partial = Path(scratch) / library.name
            command = [compiler, *flags, "-fPIC", "-shared", str(c_file), "-o", str(partial), "-lm"]
            completed = subprocess.run(command, capture_output=True, text=True, check=False)
            if completed.returncode != 0:
                lines = "\n".join(completed.stderr.strip().splitlines()[:8])
                raise ConfigurationError(f"the generated C does not compile ({' '.join(command[:-4])}):\n{lines}")
            os.replace(partial, library)
    ffi = cffi.FFI()
    for declaration in declarations:
        ffi.cdef(declaration)
    return Library(library, ffi, ffi.dlopen(str(library)), built)


class Entry:
    """A C function `name` that calls the root `root` of `program` with its parameters
    flattened (an array: its pointer and its run-time sizes; a tuple: its items), so that a
    caller passes numpy arrays and numbers (`arguments`). `text` is the C of the entry point, to
    append to the program's text."""

    def __init__(self, program: Program, root: RootFunction, name: str) -> None:
        spec = root.spec
        assert spec is not None, "build the program first"
        self.spec, self.name = spec, name
        printer = Printer(_Types(program.real_name))  # type: ignore[arg-type]
        params = [printer.ctype(p.ctype, p.name) for p in spec.params] + [printer.ctype(o.ctype, o.name) for o in spec.outputs]
        result = "void" if spec.return_kind is None else _type_name(spec.return_kind, program.real_name)
        self.declaration = f"{result} {name}({', '.join(params) or 'void'})"
        call = f"{program.function_name(root)}({', '.join([p.name for p in spec.params] + [o.name for o in spec.outputs])})"
        body = f"return {call};" if spec.return_kind is not None else f"{call};"
        self.text = f"\n{self.declaration};\n{self.declaration}\n{{\n    {body}\n}}\n"

    def arguments(self, ffi: Any, values: Sequence[Any]) -> list[Any]:
        """The C arguments for the root's arguments `values` (arrays C-contiguous, of the
        entry's types: written in place; scalars converted)."""
        args: list[Any] = []
        for param in self.spec.params:
            value: Any = values[param.path[0]]  # type: ignore[call-overload]
            rest = list(param.path[1:])
            while rest and isinstance(rest[0], int):
                value = value[rest.pop(0)]
            if rest and isinstance(rest[0], tuple):
                args.append(int(np.shape(value)[rest[0][1]]))
            elif isinstance(param.ctype, Scalar):
                args.append(float(value) if param.ctype.kind == Kind.REAL else int(value))
            elif rest and rest[0] == "data" and isinstance(param.ctype, Pointer):
                kind = param.ctype.kind
                if not (isinstance(value, np.ndarray) and value.flags.c_contiguous and value.dtype == ARRAY_DTYPES[kind]):
                    raise TypeError(f"{param.name} takes a C-contiguous {np.dtype(ARRAY_DTYPES[kind])} array")
                args.append(ffi.cast(f"{_type_name(kind, 'double').replace('ptrdiff_t', 'intptr_t')} *", value.ctypes.data))
            else:
                raise TypeError(f"unexpected parameter {param}")
        return args

    def outputs(self, ffi: Any) -> list[Any]:
        """Cells for the out-parameters (a tuple result's leaves)."""
        return [
            ffi.new(f"{_type_name(o.ctype.kind, 'double').replace('ptrdiff_t', 'intptr_t')} *")
            if isinstance(o.ctype, OutScalar)
            else ffi.new("double **")
            for o in self.spec.outputs
        ]


def _type_name(kind: Kind, real: str) -> str:
    return real if kind == Kind.REAL else C_TYPES[kind]


class _Types:
    """The printer's type names for an entry point (the rest of `Names` is not needed there)."""

    def __init__(self, real: str) -> None:
        self.real = real

    def type_name(self, kind: Kind) -> str:
        return _type_name(kind, self.real)

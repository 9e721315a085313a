"""Transpiled kernels compiled with the host compiler and called from Python (cffi), for the
tests that compare them with numba bit for bit.

    c = Compiled(kernel, [array(2), scalar()])       # transpile, compile, load
    result = c(x, 0.5)                                # the C function's result(s)
"""

from __future__ import annotations

import hashlib
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fotsm.export.toolchains import STRICT_FLOATS, WARNINGS, host_compiler
from fotsm.transpile import Argument, Program
from fotsm.transpile.cir import OutScalar, Printer, Scalar
from fotsm.transpile.kinds import C_TYPES, Kind
from fotsm.transpile.precision import DOUBLE, Precision
from fotsm.transpile.translate import ArrayReturn, ScalarReturn, TupleReturn, leaves_of

FOLDER = Path(tempfile.mkdtemp(prefix="fotsm-transpiled-"))


def c_type(kind: Kind, real: str = "double") -> str:
    return real if kind == Kind.REAL else C_TYPES[kind]


class Compiled:
    """The C of `kernel` for `arguments` (one root), compiled as a shared library."""

    def __init__(
        self, kernel: object, arguments: Sequence[Argument], precision: Precision = DOUBLE, flags: Sequence[str] = ()
    ) -> None:
        import cffi  # type: ignore[import-untyped]

        self.arguments = list(arguments)
        self.program = Program(precision, "t")
        self.root = self.program.root(kernel, self.arguments, "t_root")
        self.program.build()
        text = self.program.text()
        spec = self.root.spec
        assert spec is not None
        self.spec = spec
        real = precision.ctype
        params = [self._declare(p.ctype, p.name, real) for p in spec.params] + [
            self._declare(o.ctype, o.name, real) for o in spec.outputs
        ]
        result = "void" if spec.return_kind is None else c_type(spec.return_kind, real)
        signature = f"{result} t_entry({', '.join(params) or 'void'})"
        call = f"t_root({', '.join([p.name for p in spec.params] + [o.name for o in spec.outputs])})"
        body = f"return {call};" if spec.return_kind is not None else f"{call};"
        self.source = (
            "#include <math.h>\n#include <stddef.h>\n#include <stdint.h>\n"
            + text
            + f"\n{signature};\n{signature}\n{{\n    {body}\n}}\n"
        )
        digest = hashlib.sha256(self.source.encode()).hexdigest()[:16]
        c_file = FOLDER / f"t_{digest}.c"
        library = FOLDER / f"libt_{digest}.so"
        if not library.exists():
            c_file.write_text(self.source)
            warnings = [*WARNINGS, "-Wdouble-promotion"] if precision.name == "single" else list(WARNINGS)
            built = subprocess.run(
                [
                    host_compiler(),
                    *warnings,
                    *STRICT_FLOATS,
                    "-O2",
                    "-fPIC",
                    "-shared",
                    *flags,
                    str(c_file),
                    "-o",
                    str(library),
                    "-lm",
                ],
                capture_output=True,
                text=True,
                check=False,
            )
            if built.returncode != 0 or built.stderr.strip():
                raise AssertionError(f"the transpiled C does not compile cleanly:\n{built.stderr}\n{self.source}")
        self.ffi = cffi.FFI()
        self.ffi.cdef(signature.replace("ptrdiff_t", "intptr_t") + ";")
        self.lib = self.ffi.dlopen(str(library))

    @staticmethod
    def _declare(ctype: object, name: str, real: str) -> str:
        return Printer(_Types(real)).ctype(ctype, name)  # type: ignore[arg-type]

    def __call__(self, *values: Any) -> Any:
        """Call the C with Python values (arrays are passed by pointer, and written in place)."""
        args: list[Any] = []
        keep: list[Any] = []
        for param in self.spec.params:
            value: Any = values[param.path[0]]  # type: ignore[index]
            rest = list(param.path[1:])
            while rest and isinstance(rest[0], int):
                value = value[rest.pop(0)]
            if rest and isinstance(rest[0], tuple):
                args.append(int(np.shape(value)[rest[0][1]]))
            elif isinstance(param.ctype, Scalar):
                args.append(int(value) if param.ctype.kind != Kind.REAL else float(value))
            elif rest and rest[0] == "data":
                array = np.asarray(value)
                assert array.flags.c_contiguous and array.dtype == np.float64
                keep.append(array)
                args.append(self.ffi.cast("double *", array.ctypes.data))
            else:
                raise AssertionError(f"unexpected parameter {param}")
        outs = []
        for output in self.spec.outputs:
            if isinstance(output.ctype, OutScalar):
                cell = self.ffi.new(f"{c_type(output.ctype.kind).replace('ptrdiff_t', 'intptr_t')} *")
            else:
                cell = self.ffi.new("double **")
            outs.append(cell)
        result = self.lib.t_entry(*args, *outs)
        if self.spec.returns is None:
            return None
        if isinstance(self.spec.returns, ScalarReturn):
            return result
        leaves = [cell[0] for cell in outs]
        return _rebuild(self.spec.returns, iter(leaves))


class _Types:
    """The printer's type names for the entry point (the rest of `Names` is not needed there)."""

    def __init__(self, real: str) -> None:
        self.real = real

    def type_name(self, kind: Kind) -> str:
        return c_type(kind, self.real)


def _rebuild(shape: object, leaves: Any) -> Any:
    if isinstance(shape, TupleReturn):
        return tuple(_rebuild(item, leaves) for item in shape.items)
    if isinstance(shape, ArrayReturn):
        return next(leaves)
    return next(leaves)


_ = leaves_of


def bits(value: Any) -> Any:
    """The bit pattern of a number or array of float64 (for exact comparison)."""
    return np.asarray(value, dtype=np.float64).view(np.uint64)


def same_bits(a: Any, b: Any) -> bool:
    return bool(np.array_equal(bits(a), bits(b)))

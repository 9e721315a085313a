"""The scalar types of the kernel subset and their C types.

numba types a kernel's scalars as bool, int64 (Python's ints), the explicit numpy integers
(np.int32, np.uint32, np.int64, np.uint64) and float64. In C an int becomes the signed index
type `ptrdiff_t` (sizes, offsets, loop counters: 64-bit on the host, 32-bit on a Cortex-M4),
and the explicit numpy integers their <stdint.h> types, so that wide integers are wide only
where the source asks for them; float64 becomes the export's floating type (double, or float
in single precision).
"""

from __future__ import annotations

from enum import Enum

import numpy as np


class Kind(Enum):
    """A scalar type of the subset."""

    BOOL = "bool"
    INT = "int"
    INT32 = "int32"
    INT64 = "int64"
    UINT32 = "uint32"
    UINT64 = "uint64"
    REAL = "real"

    @property
    def integer(self) -> bool:
        """Whether it is one of the integer kinds (not bool, not real)."""
        return self in INTEGERS

    @property
    def signed(self) -> bool:
        """Whether an integer kind is signed (bool counts as signed, as numba's int64 of it)."""
        return self not in (Kind.UINT32, Kind.UINT64)

    @property
    def bits(self) -> int:
        """The width of the integer kind (Python's int: numba's 64 bits)."""
        return 32 if self in (Kind.INT32, Kind.UINT32) else 64


INTEGERS = (Kind.INT, Kind.INT32, Kind.INT64, Kind.UINT32, Kind.UINT64)
NUMERIC = (Kind.BOOL, *INTEGERS, Kind.REAL)

#: The C type of each kind but REAL (whose name is the export's).
C_TYPES = {
    Kind.BOOL: "int",
    Kind.INT: "ptrdiff_t",
    Kind.INT32: "int32_t",
    Kind.INT64: "int64_t",
    Kind.UINT32: "uint32_t",
    Kind.UINT64: "uint64_t",
}

#: The numpy dtype of each kind, for numpy's promotion rules and for evaluating constants.
DTYPES = {
    Kind.BOOL: np.dtype(np.bool_),
    Kind.INT: np.dtype(np.int64),
    Kind.INT32: np.dtype(np.int32),
    Kind.INT64: np.dtype(np.int64),
    Kind.UINT32: np.dtype(np.uint32),
    Kind.UINT64: np.dtype(np.uint64),
    Kind.REAL: np.dtype(np.float64),
}

#: numpy scalar types that name a kind (`np.uint64(x)` converts to it).
NUMPY_KINDS = {
    np.bool_: Kind.BOOL,
    np.int32: Kind.INT32,
    np.int64: Kind.INT64,
    np.uint32: Kind.UINT32,
    np.uint64: Kind.UINT64,
    np.float64: Kind.REAL,
}


def kind_of_value(value: object) -> Kind | None:
    """The kind of a Python or numpy number (None for anything else): a Python int is INT
    (UINT64 beyond int64, as numba types it), a float REAL."""
    if isinstance(value, bool | np.bool_):
        return Kind.BOOL
    if isinstance(value, np.generic):
        return NUMPY_KINDS.get(type(value))
    if isinstance(value, int):
        return Kind.INT if -(2**63) <= value < 2**63 else (Kind.UINT64 if 0 <= value < 2**64 else None)
    if isinstance(value, float):
        return Kind.REAL
    return None


def wrap(value: int, kind: Kind) -> int:
    """An integer as `kind` holds it: two's complement wrap-around to its width."""
    bits = kind.bits
    value &= (1 << bits) - 1
    if kind.signed and value >= 1 << (bits - 1):
        value -= 1 << bits
    return value

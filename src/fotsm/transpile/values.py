"""What an expression of a kernel is while it is translated: its value in the C, and what is
known of it when the C is generated.

- `ScalarValue`: a number; `const` its value when it is fixed at generation (a literal, a
  module constant, a specialised argument, a parameter baked into the C), `known` its value
  when it is read from a vector whose contents are known (the export's packed parameters)
  but still read at run time - until a branch or a size needs it (then it is baked).
- `ArrayValue`: a float array (a pointer, and its extents, each with its C expression and its
  size when static), the `PointerNode` that decides whether the C type is `const`, and the
  contents when known (a root vector and the offset of the view into it).
- `FunctionValue` (a kernel or function, bound at generation: C calls it directly),
  `TupleValue`, `ConstArrayValue` (a module-level tuple of numbers), `ModuleValue` (np, math),
  `BuiltinValue` (abs, min, int, np.sign, ...), `NoneValue`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fotsm.transpile.cir import Expr, Lit, PointerNode
from fotsm.transpile.kinds import Kind
from fotsm.transpile.semantics import Number, Operand


class Root:
    """A vector whose contents the generator knows (an argument of a root function), named in
    the list of baked entries; `bakeable`: whether its entries may be fixed in the C (True,
    False, or the set of the entries that may be: a sweep keeps the entries it varies out)."""

    def __init__(self, name: str, values: np.ndarray, bakeable: bool | frozenset[int] = True) -> None:
        self.name = name
        self.values = np.ascontiguousarray(values, dtype=np.float64)
        self.bakeable = bakeable

    def may_bake(self, index: int) -> bool:
        return self.bakeable if isinstance(self.bakeable, bool) else index in self.bakeable

    def __repr__(self) -> str:
        return f"Root({self.name!r}, size={self.values.size})"


#: One entry of a root vector: (root, index).
Entry = tuple[Root, int]


@dataclass(frozen=True)
class Known:
    """A value the generator knows that the C reads at run time: from `entries` of roots."""

    value: Number
    entries: frozenset[Entry]


@dataclass(frozen=True)
class ScalarValue:
    kind: Kind
    code: Expr
    const: Number | None = None
    known: Known | None = None
    #: known to be >= 0 (a size, a loop counter counting from 0 up, a sum of such): an index
    #: numba would not wrap around
    nonneg: bool = False

    @property
    def operand(self) -> Operand:
        return Operand(self.kind, self.code, self.const)

    @property
    def non_negative(self) -> bool:
        """Whether the value is >= 0 for certain (unsigned, a bool, a constant, or `nonneg`)."""
        if self.kind in (Kind.UINT32, Kind.UINT64, Kind.BOOL) or self.nonneg:
            return True
        return self.const is not None and not isinstance(self.const, float) and self.const >= 0


@dataclass(frozen=True)
class Extent:
    """One dimension of an array: the C expression of its size, and the size when static."""

    code: Expr
    static: int | None = None

    @classmethod
    def fixed(cls, size: int) -> Extent:
        return cls(Lit(str(size)), size)


@dataclass(frozen=True)
class Contents:
    """Known contents of an array: it starts at `offset` of the vector of `root`."""

    root: Root
    offset: int

    def read(self, index: int) -> Known | None:
        at = self.offset + index
        if not 0 <= at < self.root.values.size:
            return None
        return Known(float(self.root.values[at]), frozenset({(self.root, at)}))


@dataclass(frozen=True)
class ArrayValue:
    ndim: int
    data: Expr
    shape: tuple[Extent, ...]
    node: PointerNode
    contents: Contents | None = None
    kind: Kind = Kind.REAL
    #: the parameter pointer this array views and its static offset from it, when known
    origin: tuple[PointerNode, int] | None = None

    def view(self, data: Expr, shape: tuple[Extent, ...], offset: int | None) -> ArrayValue:
        """A view of this array starting `offset` elements in (None: not static)."""
        contents = (
            None if self.contents is None or offset is None else Contents(self.contents.root, self.contents.offset + offset)
        )
        origin = None if self.origin is None or offset is None else (self.origin[0], self.origin[1] + offset)
        return ArrayValue(len(shape), data, shape, self.node, contents, self.kind, origin)

    @property
    def size(self) -> Extent:
        """The number of elements."""
        if self.ndim == 1:
            return self.shape[0]
        from fotsm.transpile.cir import Bin

        rows, cols = self.shape
        static = None if rows.static is None or cols.static is None else rows.static * cols.static
        return Extent(Bin("*", rows.code, cols.code), static)


@dataclass(frozen=True)
class FunctionValue:
    target: Any


@dataclass(frozen=True)
class TupleValue:
    items: tuple[Value, ...]


@dataclass(frozen=True)
class ConstArrayValue:
    """A module-level tuple of numbers, printed as a `static const` array."""

    name: str
    values: tuple[Number, ...]
    kind: Kind


@dataclass(frozen=True)
class ModuleValue:
    module: Any


@dataclass(frozen=True)
class BuiltinValue:
    """A function or type the semantics know (`abs`, `np.sign`, `np.uint64`, `math.floor`, ...)."""

    name: str
    target: Any = field(default=None, compare=False)


@dataclass(frozen=True)
class NoneValue:
    pass


Value = ScalarValue | ArrayValue | FunctionValue | TupleValue | ConstArrayValue | ModuleValue | BuiltinValue | NoneValue


def signature(value: Value) -> tuple[object, ...]:
    """What a specialisation of a callee depends on, of one argument: its kind and constant or
    known value (a scalar), its shape and known contents (an array), its identity (a function)."""
    if isinstance(value, ScalarValue):
        known = None if value.known is None else (value.known.value, tuple(sorted((id(r), i) for r, i in value.known.entries)))
        return ("s", value.kind, _exact(value.const), known, value.non_negative)
    if isinstance(value, ArrayValue):
        contents = None if value.contents is None else (id(value.contents.root), value.contents.offset)
        return ("a", value.ndim, value.kind, tuple(e.static for e in value.shape), contents)
    if isinstance(value, FunctionValue):
        return ("f", id(getattr(value.target, "py_func", value.target)))
    if isinstance(value, TupleValue):
        return ("t", tuple(signature(item) for item in value.items))
    if isinstance(value, ConstArrayValue):
        return ("c", value.name, value.values)
    if isinstance(value, ModuleValue):
        return ("m", id(value.module))
    if isinstance(value, BuiltinValue):
        return ("b", value.name)
    return ("n",)


def _exact(value: Number | None) -> object:
    """A constant as a key: floats by their bits (-0.0 is not 0.0)."""
    if isinstance(value, float):
        return ("float", np.float64(value).tobytes())
    return value

"""Named layouts of the flat float64 vectors that kernels read (law parameters, plant parameters,
packed signals): names to offsets, packing with size checks, and views by name.

A kernel takes its parameters as one flat array. A `Layout` names its entries once: a header of
scalar fields at fixed offsets, then blocks whose sizes follow from the header (n entries of
beta, l (n + 1) centres, ...), the last one possibly running to the end. Kernels read the header
through module-level integer constants taken from the layout at import, which numba compiles as
literals, so a named field costs nothing at run time (numba cannot read a `Layout`'s
attributes: take every offset and size a kernel uses as a module-level int):

    PARAMS = Layout("order", "gain", blocks=(Block("beta", "order"),))
    P_ORDER, P_GAIN = PARAMS.offsets("order", "gain")     # 0, 1
    params = PARAMS.pack(order=2, gain=1.5, beta=[1.0, 2.0])   # [2, 1.5, 1, 2]
    PARAMS.view(params, "beta")                             # array([1., 2.])

Python packs and reads by name (`pack`, `view`, `unpack`); a kernel slices a block from the
offset `layout.size` (where the blocks start) and the sizes it reads from the header.

A block's size may also be a *dimension*: a size the vector does not hold, because its reader
knows it (the n states of a sensor's per-state blocks, the kernel's `x.size`). It is given by
keyword to `pack`, `unpack`, `view`, `start` and `length`. Where the blocks all have one size,
block p starts at `size + p * that size`: `positions` gives the p of each name and the kernel
`block_start` gives its offset:

    SENSOR = Layout("active", blocks=(Block("level", "states"), Block("resolution", "states")),
                    dimensions=("states",))
    S_LEVEL, S_RESOLUTION = SENSOR.positions("level", "resolution")    # 0, 1
    resolution = block_start(SENSOR.size, S_RESOLUTION, n)              # in a kernel: params[resolution + i]
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from numbers import Real
from typing import Any

import numpy as np

from fotsm.errors import ConfigurationError
from fotsm.kernels.jit import kernel

#: How a block's size follows from the header's values: a fixed count, the name of a header
#: field or of a dimension holding it, a function of the header (and dimensions), or None for
#: "the rest of the vector" (last block).
Size = int | str | Callable[[Mapping[str, float]], "int | None"] | None


@dataclass(frozen=True)
class Block:
    """A named run of entries after the header; `size` as described by `Size`; `layout` the
    block's own layout, when its entries have names of their own (see `Layout.names`)."""

    name: str
    size: Size = None
    layout: Layout | None = None

    def length(self, header: Mapping[str, float]) -> int | None:
        """The block's number of entries for these header values (None: to the end)."""
        if self.size is None or isinstance(self.size, int):
            return self.size
        if isinstance(self.size, str):
            return int(header[self.size])
        return self.size(header)


class Layout:
    """Scalar header fields at offsets 0, 1, ..., then `blocks` in order; `dimensions` name
    block sizes that are given, not stored (see the module)."""

    def __init__(self, *fields: str, blocks: Sequence[Block] = (), dimensions: Sequence[str] = ()) -> None:
        names = [*fields, *(block.name for block in blocks), *dimensions]
        repeated = sorted({name for name in names if names.count(name) > 1})
        if repeated:
            raise ValueError(f"layout names must be distinct; repeated: {', '.join(repeated)}")
        self.fields: tuple[str, ...] = tuple(fields)
        self.blocks: tuple[Block, ...] = tuple(blocks)
        self.dimensions: tuple[str, ...] = tuple(dimensions)
        self._offsets = {name: i for i, name in enumerate(fields)}

    @property
    def size(self) -> int:
        """The header's number of entries: the offset of the first block."""
        return len(self.fields)

    def offset(self, name: str) -> int:
        """The offset of the header field `name`."""
        try:
            return self._offsets[name]
        except KeyError:
            raise KeyError(f"no header field {name!r}; the fields are {', '.join(self.fields)}") from None

    def offsets(self, *names: str) -> tuple[int, ...]:
        """The offsets of the header fields `names`, in that order (for a tuple unpack)."""
        return tuple(self.offset(name) for name in names)

    def start(self, name: str, **header: float) -> int:
        """The offset of the block `name` in a vector with these header values (and dimensions)."""
        at = self.size
        for block in self.blocks:
            if block.name == name:
                return at
            length = block.length(header)
            if length is None:
                break
            at += length
        raise KeyError(f"no block {name!r} at a known offset; the blocks are {', '.join(b.name for b in self.blocks)}")

    def length(self, **header: float) -> int:
        """The vector's number of entries for these header values (and dimensions)."""
        return self.size + sum(int(block.length(header) or 0) for block in self.blocks)

    def positions(self, *names: str) -> tuple[int, ...]:
        """The position p of each block `names` in a run of blocks that all have the size of the
        first: block p starts at `size + p * that size` (a kernel's `block_start`)."""
        known = [block.name for block in self.blocks]
        found = []
        for name in names:
            if name not in known:
                raise KeyError(f"no block {name!r}; the blocks are {', '.join(known)}")
            p = known.index(name)
            if any(block.size != self.blocks[0].size for block in self.blocks[: p + 1]):
                raise ValueError(f"block {name!r} does not follow blocks of one size; its start is not size + p * size")
            found.append(p)
        return tuple(found)

    def pack(self, **values: Any) -> np.ndarray:
        """The vector of these values: a number for each header field, a 1-D sequence for each
        block, of the size its rule gives, and each dimension's size. A missing, unknown or
        wrongly sized value is refused."""
        expected = set(self.fields) | {block.name for block in self.blocks} | set(self.dimensions)
        missing, unknown = sorted(expected - set(values)), sorted(set(values) - expected)
        if missing or unknown:
            raise ConfigurationError(
                f"layout values missing: {', '.join(missing) or 'none'}; unknown: {', '.join(unknown) or 'none'}"
            )
        header: dict[str, float] = {name: int(values[name]) for name in self.dimensions}
        for name in self.fields:
            value = values[name]
            if isinstance(value, bool) or not isinstance(value, Real | np.number):
                raise ConfigurationError(f"layout field {name} must be a number; got {value!r}")
            header[name] = float(value)
        parts = [np.array([header[name] for name in self.fields], dtype=np.float64)]
        for block in self.blocks:
            array = np.asarray(values[block.name], dtype=np.float64)
            length = block.length(header)
            if array.ndim != 1 or (length is not None and array.size != length):
                raise ConfigurationError(
                    f"layout block {block.name} must be 1-D with {length if length is not None else 'any number of'} "
                    f"entries; got shape {array.shape}"
                )
            parts.append(array)
        return np.ascontiguousarray(np.concatenate(parts))

    def header(self, vector: np.ndarray) -> dict[str, float]:
        """The header fields of `vector` by name."""
        return {name: float(vector[i]) for i, name in enumerate(self.fields)}

    def unpack(self, vector: np.ndarray, **dimensions: int) -> dict[str, Any]:
        """Every field (a float) and block (a view of `vector`) by name; the layout's
        `dimensions` given by keyword."""
        missing = sorted(set(self.dimensions) - set(dimensions))
        if missing:
            raise KeyError(f"give the layout's dimensions {', '.join(missing)} to read it")
        values: dict[str, Any] = {**dimensions, **self.header(vector)}
        at = self.size
        for block in self.blocks:
            length = block.length(values)
            stop = vector.size if length is None else at + length
            values[block.name] = vector[at:stop]
            at = stop
        for name in dimensions:
            del values[name]
        return values

    def names(self, vector: np.ndarray) -> tuple[str, ...]:
        """A name for every entry of `vector`: the header's fields, then each block's entries,
        `name1`, `name2`, ... (or the names of the block's own layout), for tables of the
        entries (C export's header)."""
        names = list(self.fields)
        for block, values in zip(self.blocks, list(self.unpack(vector).values())[self.size :], strict=True):
            if block.layout is not None and values.size:
                names += block.layout.names(values)
            else:
                names += [f"{block.name}{i}" for i in range(1, values.size + 1)]
        return tuple(names)

    def view(self, vector: np.ndarray, name: str, **dimensions: int) -> Any:
        """The field (a float) or block (a view of `vector`) `name`."""
        values = self.unpack(vector, **dimensions)
        if name not in values:
            raise KeyError(f"no field or block {name!r}; the layout has {', '.join(values)}")
        return values[name]


@kernel
def block_start(start, position, count):  # type: ignore[no-untyped-def]
    """The offset of block number `position` in a run of blocks of `count` entries each from
    offset `start` on (`Layout.positions`): its entry i is at `block_start(...) + i`."""
    return start + position * count

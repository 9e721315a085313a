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
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from numbers import Real
from typing import Any

import numpy as np

from fotsm.errors import ConfigurationError

#: How a block's size follows from the header's values: a fixed count, the name of a header
#: field holding it, a function of the header, or None for "the rest of the vector" (last block).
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
    """Scalar header fields at offsets 0, 1, ..., then `blocks` in order."""

    def __init__(self, *fields: str, blocks: Sequence[Block] = ()) -> None:
        names = [*fields, *(block.name for block in blocks)]
        repeated = sorted({name for name in names if names.count(name) > 1})
        if repeated:
            raise ValueError(f"layout names must be distinct; repeated: {', '.join(repeated)}")
        self.fields: tuple[str, ...] = tuple(fields)
        self.blocks: tuple[Block, ...] = tuple(blocks)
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
        """The offset of the block `name` in a vector with these header values."""
        at = self.size
        for block in self.blocks:
            if block.name == name:
                return at
            length = block.length(header)
            if length is None:
                break
            at += length
        raise KeyError(f"no block {name!r} at a known offset; the blocks are {', '.join(b.name for b in self.blocks)}")

    def pack(self, **values: Any) -> np.ndarray:
        """The vector of these values: a number for each header field, a 1-D sequence for each
        block, of the size its rule gives. A missing, unknown or wrongly sized value is refused."""
        expected = set(self.fields) | {block.name for block in self.blocks}
        missing, unknown = sorted(expected - set(values)), sorted(set(values) - expected)
        if missing or unknown:
            raise ConfigurationError(
                f"layout values missing: {', '.join(missing) or 'none'}; unknown: {', '.join(unknown) or 'none'}"
            )
        header: dict[str, float] = {}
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

    def unpack(self, vector: np.ndarray) -> dict[str, Any]:
        """Every field (a float) and block (a view of `vector`) by name."""
        values: dict[str, Any] = self.header(vector)
        at = self.size
        for block in self.blocks:
            length = block.length(values)
            stop = vector.size if length is None else at + length
            values[block.name] = vector[at:stop]
            at = stop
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

    def view(self, vector: np.ndarray, name: str) -> Any:
        """The field (a float) or block (a view of `vector`) `name`."""
        values = self.unpack(vector)
        if name not in values:
            raise KeyError(f"no field or block {name!r}; the layout has {', '.join(values)}")
        return values[name]

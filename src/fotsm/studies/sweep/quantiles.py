"""Exact percentiles of a column read in chunks, in memory that does not grow with its length.

A sweep's rows are on disk, one file per chunk; its summary needs the median, p90, p99 and
maximum of a few columns. `StreamedPercentiles` finds them exactly, equal to `np.percentile`
(linear interpolation) of the whole column, by reading the chunks a few times:

- each float64 maps to a 64-bit key whose unsigned order is the order of the numbers
  (`sortable`);
- a pass counts the keys per bin of their first 20 bits (about a million counters), or of
  their next 16 bits within the bins still searched; the running counts give the bin that
  holds each rank wanted;
- a bin of at most `COLLECT` keys is read whole in the next pass and sorted; a bin of one key
  (all its numbers equal) needs no pass.

A column of at most `COLLECT` numbers is kept whole in the first pass and handed to
`np.percentile` itself; a longer one takes two passes (a third when more than `COLLECT`
numbers share their first 20 bits: sign, exponent and 8 bits of mantissa), never more than
five.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

#: Keys kept in memory per searched bin (512 kB).
COLLECT = 1 << 16
BITS = 20
#: The digits of the narrower bins: 65,536 counters each (a column has few bins searched).
NARROWER_BITS = 16
SIGN = np.uint64(1 << 63)


def sortable(values: np.ndarray) -> np.ndarray:
    """Keys of float64 numbers whose unsigned order is the numbers' order (-inf < ... < inf)."""
    bits = np.ascontiguousarray(values, dtype=np.float64).view(np.uint64)
    return np.where(bits & SIGN, ~bits, bits | SIGN)


def unsortable(keys: np.ndarray) -> np.ndarray:
    """The numbers of `sortable` keys."""
    keys = np.asarray(keys, dtype=np.uint64)
    return np.where(keys & SIGN, keys & ~SIGN, ~keys).view(np.float64)


def linear_percentiles(n: int, percentiles: Sequence[float], order_statistic: Callable[[int], float]) -> list[float]:
    """`np.percentile(a, percentiles)` of a column `a` of `n` numbers given its order
    statistics: the method "linear", with numpy's own arithmetic (virtual index (n - 1) q,
    weight gamma = index - floor(index), and its two-sided interpolation)."""
    q = np.true_divide(np.asarray(percentiles, dtype=np.float64), 100)
    virtual = (n - 1) * q
    below = np.floor(virtual)
    gamma = virtual - below
    results = []
    for index, weight in zip(below.astype(np.int64), gamma, strict=True):
        a = order_statistic(min(int(index), n - 1))
        b = order_statistic(min(int(index) + 1, n - 1))
        difference = b - a
        results.append(float(b - difference * (1 - weight) if weight >= 0.5 else a + difference * weight))
    return results


class _Counter:
    """Counts of `bits`-bit digits, added in batches of about as many digits as counters, so
    that a chunk costs its length and not the 2^bits counters."""

    def __init__(self, bits: int) -> None:
        self.counts = np.zeros(1 << bits, dtype=np.int64)
        self.waiting: list[np.ndarray] = []
        self.size = 0

    def add(self, digits: np.ndarray) -> None:
        self.waiting.append(digits)
        self.size += digits.size
        if self.size >= self.counts.size:
            self.totals()

    def totals(self) -> np.ndarray:
        """The counts of every digit added so far."""
        if self.waiting:
            self.counts += np.bincount(np.concatenate(self.waiting), minlength=self.counts.size)
            self.waiting, self.size = [], 0
        return self.counts


@dataclass
class _Bin:
    """Keys whose top `64 - shift` bits equal those of `prefix`, and the ranks sought in it
    (ranks counted from the bin's first key)."""

    prefix: int
    shift: int
    count: int
    ranks: dict[int, int]  # rank in the column -> rank in this bin
    counter: _Counter | None = None
    kept: list[np.ndarray] = field(default_factory=list)

    @property
    def step(self) -> int:
        """The bits of the digits counted in this bin."""
        return min(BITS if self.shift == 64 else NARROWER_BITS, self.shift)

    def select(self, keys: np.ndarray) -> np.ndarray:
        return keys if self.shift == 64 else keys[(keys >> np.uint64(self.shift)) == np.uint64(self.prefix)]

    def add(self, keys: np.ndarray) -> None:
        inside = self.select(keys)
        if self.count <= COLLECT:
            self.kept.append(inside)
            return
        step = self.step
        if self.counter is None:
            self.counter = _Counter(step)
        self.counter.add(((inside >> np.uint64(self.shift - step)) & np.uint64((1 << step) - 1)).astype(np.uint32))

    def split(self) -> tuple[dict[int, int], list[_Bin]]:
        """After a pass: the keys of the ranks it settled, and the narrower bins still searched."""
        if self.count <= COLLECT:
            ordered = np.sort(np.concatenate(self.kept))
            return {rank: int(ordered[local]) for rank, local in self.ranks.items()}, []
        assert self.counter is not None
        step = self.step
        counts = self.counter.totals()
        before = np.concatenate(([0], np.cumsum(counts)))
        settled: dict[int, int] = {}
        narrower: dict[int, _Bin] = {}
        for rank, local in self.ranks.items():
            digit = int(np.searchsorted(before, local, side="right")) - 1
            prefix, shift = (self.prefix << step) | digit, self.shift - step
            if shift == 0:
                settled[rank] = prefix
                continue
            part = narrower.setdefault(digit, _Bin(prefix, shift, int(counts[digit]), {}))
            part.ranks[rank] = local - int(before[digit])
        return settled, list(narrower.values())


class StreamedPercentiles:
    """`np.percentile(column, percentiles)` and the maximum of a column given chunk by chunk;
    call `add` for every chunk of a pass, then `end_pass`, until `done`."""

    def __init__(self, percentiles: Sequence[float]) -> None:
        self.percentiles = tuple(percentiles)
        self.n, self.nan = 0, False
        self.whole: list[np.ndarray] | None = []
        self.counter = _Counter(BITS)
        self.bins: list[_Bin] = []
        self.keys: dict[int, int] = {}
        self.result: list[float] | None = None
        self.first = True

    @property
    def done(self) -> bool:
        """Whether the percentiles are known."""
        return self.result is not None

    def add(self, values: np.ndarray) -> None:
        """The numbers of one chunk (the same chunks, in the same order, in every pass)."""
        if not self.first:
            keys = sortable(values)
            for searched in self.bins:
                searched.add(keys)
            return
        self.n += values.size
        self.nan = self.nan or bool(np.isnan(values).any())
        if self.whole is not None:
            self.whole.append(np.asarray(values, dtype=np.float64))
            if self.n > COLLECT:
                self.whole = None
        self.counter.add((sortable(values) >> np.uint64(64 - BITS)).astype(np.uint32))

    def end_pass(self) -> None:
        """Settle what this pass found."""
        if self.first:
            self.first = False
            if self.n == 0 or self.nan or self.whole is not None:
                self._finish_small()
                return
            ranks = {index: index for index in self._ranks()}
            root = _Bin(0, 64, self.n, ranks, counter=self.counter)
            settled, self.bins = root.split()
        else:
            settled = {}
            narrower: list[_Bin] = []
            for searched in self.bins:
                found, parts = searched.split()
                settled.update(found)
                narrower += parts
            self.bins = narrower
        self.keys.update(settled)
        if not self.bins:
            values = {rank: float(unsortable(np.array([key], dtype=np.uint64))[0]) for rank, key in self.keys.items()}
            self.result = [*linear_percentiles(self.n, self.percentiles, values.__getitem__), values[self.n - 1]]

    def _ranks(self) -> list[int]:
        virtual = (self.n - 1) * np.true_divide(np.asarray(self.percentiles, dtype=np.float64), 100)
        below = np.floor(virtual).astype(np.int64)
        return sorted({min(int(i), self.n - 1) for i in (*below, *(below + 1))} | {self.n - 1})

    def _finish_small(self) -> None:
        if self.n == 0:
            self.result = []
            return
        if self.whole is None:  # a NaN among more than COLLECT numbers: numpy's answer is NaN
            self.result = [float("nan")] * (len(self.percentiles) + 1)
            return
        column = np.concatenate(self.whole)
        self.result = [*(float(v) for v in np.percentile(column, self.percentiles)), float(np.max(column))]
        self.whole = None

    @property
    def values(self) -> list[float]:
        """The percentiles, then the maximum ([] for an empty column)."""
        assert self.result is not None
        return self.result

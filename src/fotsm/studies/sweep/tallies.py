"""What a sweep's summary counts, gathered from its rows a chunk at a time.

A tally reads a few columns of every chunk in a pass, and may need another pass (the bins of
a heat map are known only once the range of its axes is, a percentile once its neighbourhood
is): `gather` runs passes over the chunks until every tally is done, reading in each pass the
columns its tallies still need. Memory holds one chunk and the tallies' counters, whatever
the number of rows; every result equals the one computed on all rows at once.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, Protocol

import numpy as np

from fotsm.kernels.status import Status
from fotsm.studies.sweep.quantiles import StreamedPercentiles

Rows = Mapping[str, np.ndarray]
#: The distinct values an axis shows as they are (a grid's points); beyond, equal bins.
MAX_LEVELS = 25
BINS = 16
OK, INVALID = Status.OK.outcome, Status.INVALID_PARAMETERS.outcome


class Tally(Protocol):
    """Something counted over the rows, in passes."""

    @property
    def columns(self) -> tuple[str, ...]:
        """The columns the next pass reads."""

    @property
    def done(self) -> bool:
        """Whether it needs no further pass."""

    def add(self, rows: Rows) -> None:
        """One chunk's columns."""

    def end_pass(self) -> None:
        """Called after the last chunk of a pass."""


def gather(chunks: Callable[[list[str]], Iterable[Rows]], tallies: Sequence[Tally]) -> None:
    """Run passes over `chunks(columns)` (every chunk, in the same order each time) until
    every tally is done."""
    while active := [tally for tally in tallies if not tally.done]:
        names = sorted({name for tally in active for name in tally.columns})
        for rows in chunks(names):
            for tally in active:
                tally.add(rows)
        for tally in active:
            tally.end_pass()


class Counts:
    """How many trajectories converged, diverged, stopped early, or had invalid parameters."""

    columns = ("converged", "diverged", "outcome")

    def __init__(self) -> None:
        self.total = self.converged = self.diverged = self.stopped_early = self.invalid = 0
        self.done = False

    def add(self, rows: Rows) -> None:
        outcome = rows["outcome"]
        self.total += outcome.size
        self.converged += int(np.count_nonzero(rows["converged"]))
        self.diverged += int(np.count_nonzero(rows["diverged"]))
        self.invalid += int(np.count_nonzero(outcome == INVALID))
        self.stopped_early += int(np.count_nonzero((outcome != OK) & (outcome != INVALID)))

    def end_pass(self) -> None:
        self.done = True


class FirstInvalid:
    """The first trajectory whose parameters were refused, and why (None when none was)."""

    columns = ("trajectory", "outcome", "reason")

    def __init__(self) -> None:
        self.found: dict[str, Any] | None = None
        self.done = False

    def add(self, rows: Rows) -> None:
        if self.found is None:
            refused = np.flatnonzero(rows["outcome"] == INVALID)
            if refused.size:
                first = int(refused[0])
                self.found = {"trajectory": int(rows["trajectory"][first]), "reason": str(rows["reason"][first])}

    def end_pass(self) -> None:
        self.done = True


class Statistic:
    """The median, p90, p99 and maximum of a column over the converged rows (`among =
    "converged"`) or the rows that ran to the end (`among = "ok"`), exactly."""

    def __init__(self, column: str, among: str) -> None:
        self.column, self.among = column, among
        self.columns = (column, "converged" if among == "converged" else "outcome")
        self.percentiles = StreamedPercentiles((50, 90, 99))

    @property
    def done(self) -> bool:
        return self.percentiles.done

    def add(self, rows: Rows) -> None:
        chosen = rows["converged"] if self.among == "converged" else rows["outcome"] == OK
        self.percentiles.add(rows[self.column][chosen])

    def end_pass(self) -> None:
        self.percentiles.end_pass()

    @property
    def values(self) -> dict[str, float] | None:
        """median, p90, p99, max; None if no row counts."""
        found = self.percentiles.values
        return dict(zip(("median", "p90", "p99", "max"), found, strict=True)) if found else None


class Axis:
    """The cells of one swept column on a figure: its distinct values (a grid's, up to
    `MAX_LEVELS`), else `BINS` equal bins over its range."""

    def __init__(self, column: str) -> None:
        self.column = column
        self.distinct: np.ndarray | None = np.empty(0)
        self.low, self.high = np.inf, -np.inf

    def observe(self, values: np.ndarray) -> None:
        """A chunk's values (first pass)."""
        if values.size:
            self.low, self.high = min(self.low, float(values.min())), max(self.high, float(values.max()))
        if self.distinct is not None:
            self.distinct = np.union1d(self.distinct, values)
            if self.distinct.size > MAX_LEVELS:
                self.distinct = None

    @property
    def edges(self) -> np.ndarray:
        return np.linspace(self.low, self.high, BINS + 1)

    def cells(self, values: np.ndarray) -> np.ndarray:
        """Each value's cell."""
        if self.distinct is not None:
            return np.searchsorted(self.distinct, values)
        return np.clip(np.digitize(values, self.edges) - 1, 0, BINS - 1)

    @property
    def labels(self) -> list[str]:
        """The cells' labels: the values, or the bins' centres."""
        if self.distinct is not None:
            return [f"{v:.3g}" for v in self.distinct]
        edges = self.edges
        return [f"{0.5 * (a + b):.3g}" for a, b in itertools.pairwise(edges)]


class SuccessCells:
    """The share of converged trajectories per cell of one swept column (a curve) or two (a
    heat map, rows the second column): the axes' cells in a first pass, the counts in a second."""

    def __init__(self, columns: Sequence[str]) -> None:
        self.axes = [Axis(column) for column in columns]
        self.passes = 0
        self.total = self.hits = np.zeros(0)

    @property
    def columns(self) -> tuple[str, ...]:
        return (*(axis.column for axis in self.axes), "converged")

    @property
    def done(self) -> bool:
        return self.passes == 2

    def add(self, rows: Rows) -> None:
        if self.passes == 0:
            for axis in self.axes:
                axis.observe(rows[axis.column])
            return
        cells = tuple(axis.cells(rows[axis.column]) for axis in reversed(self.axes))
        np.add.at(self.total, cells, 1.0)
        np.add.at(self.hits, cells, rows["converged"].astype(float))

    def end_pass(self) -> None:
        self.passes += 1
        if self.passes == 1:
            self.total = np.zeros([len(axis.labels) for axis in reversed(self.axes)])
            self.hits = np.zeros_like(self.total)

    @property
    def rate(self) -> np.ndarray:
        """Converged / all per cell (NaN for an empty cell)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.total > 0, self.hits / self.total, np.nan)


class ConvergenceHistogram:
    """The histogram of the converged rows' convergence times, with matplotlib's bins for
    them: min(40, max(5, sqrt(n))) equal bins over their range."""

    columns = ("t_conv", "converged")

    def __init__(self) -> None:
        self.n, self.low, self.high = 0, np.inf, -np.inf
        self.passes = 0
        self.edges, self.counts = np.zeros(0), np.zeros(0, dtype=np.int64)

    @property
    def done(self) -> bool:
        return self.passes == 2 or (self.passes == 1 and self.n == 0)

    def add(self, rows: Rows) -> None:
        times = rows["t_conv"][rows["converged"]]
        if self.passes == 0:
            self.n += times.size
            if times.size:
                self.low, self.high = min(self.low, float(times.min())), max(self.high, float(times.max()))
            return
        self.counts += np.histogram(times, bins=self.edges)[0]

    def end_pass(self) -> None:
        self.passes += 1
        if self.passes == 1 and self.n:
            bins = min(40, max(5, int(np.sqrt(self.n))))
            self.edges = np.histogram_bin_edges(np.array([self.low, self.high]), bins=bins)
            self.counts = np.zeros(bins, dtype=np.int64)


class WorstRows:
    """The `count` worst simulated trajectories: diverged, stopped, not converged, then the
    slowest, then the widest residual band (invalid parameters are not simulated); ties in
    trajectory order. Keeps the `count` worst rows seen so far, all their columns."""

    def __init__(self, count: int, columns: Iterable[str]) -> None:
        self.count = count
        self.columns = tuple(
            dict.fromkeys(("trajectory", *columns, "t_conv", "residual_band", "converged", "diverged", "outcome"))
        )
        self.rows: dict[str, np.ndarray] | None = None
        self.done = False

    @staticmethod
    def _order(rows: Rows) -> np.ndarray:
        outcome = rows["outcome"]
        rank = np.where(rows["diverged"], 0, np.where(outcome != OK, 1, np.where(rows["converged"], 3, 2)))
        slowest = -np.nan_to_num(rows["t_conv"], posinf=1e300)
        widest = -np.nan_to_num(rows["residual_band"], posinf=1e300)
        return np.lexsort((widest, slowest, rank))

    def add(self, rows: Rows) -> None:
        simulated = rows["outcome"] != INVALID
        fresh = {name: rows[name][simulated] for name in self.columns}
        merged = fresh if self.rows is None else {name: np.concatenate((self.rows[name], fresh[name])) for name in self.columns}
        keep = self._order(merged)[: self.count]
        self.rows = {name: values[keep] for name, values in merged.items()}

    def end_pass(self) -> None:
        self.done = True

    def worst(self) -> list[dict[str, Any]]:
        """The rows, worst first, each as {column: value}."""
        if self.rows is None:
            return []
        size = len(self.rows["trajectory"])
        return [{name: values[i] for name, values in self.rows.items()} for i in range(size)]

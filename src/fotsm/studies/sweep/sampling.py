"""Every trajectory's parameters, drawn from the distributions of a [sweep] table.

- Grids are crossed: a vector's components, then the grids of all parameters, in the order
  the file gives them. Trajectory i takes grid point i mod G, which spreads the N trajectories
  over the G grid points as evenly as possible: each gets floor(N / G) of them, and the first
  N mod G points one more. The points are never built: G is counted from the grids' axes
  (Python integers, so it cannot overflow), and trajectory i's point is found by unravelling
  i mod G over the axes.
- Random draws are made in blocks of `BLOCK` trajectories, each block from its own generator
  seeded by (seed, the parameter's path, the block's number): trajectory i's values depend
  on the file and the seed only, not on how the trajectories are split into tasks, nor on
  which other parameters are swept.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from fotsm.errors import ConfigurationError
from fotsm.files.experiment_schema import Grid, Normal, Uniform

BLOCK = 1024
Distribution = Uniform | Normal | Grid


@dataclass(frozen=True)
class SweptParameter:
    """One value of the experiment file that the sweep varies: its path in the file (e.g.
    `controller.k_eta`, `system.x0`), the value the file gives (None if it gives none), its
    number of components, and its distribution."""

    path: str
    base: Any
    size: int
    distribution: Distribution

    @property
    def is_vector(self) -> bool:
        """Whether the value is a list (x0, beta, ...) rather than a number."""
        return isinstance(self.base, list) or (self.base is None and self.size > 1)

    @property
    def columns(self) -> tuple[str, ...]:
        """The result columns: the path, with _1.._n for the components of a vector."""
        if not self.is_vector:
            return (self.path,)
        return tuple(f"{self.path}_{i}" for i in range(1, self.size + 1))

    def plain(self, values: np.ndarray) -> Any:
        """The sampled components as the file would give them (a number or a list)."""
        if self.is_vector:
            return [float(v) for v in values]
        value = float(values[0])
        return int(value) if isinstance(self.base, int) and value.is_integer() else value


def _broadcast(values: list[float], size: int, what: str) -> np.ndarray:
    if len(values) not in (1, size):
        raise ValueError(f"{what} has {len(values)} entries; the value has {size} component(s): give 1 or {size}")
    return np.array(values * size if len(values) == 1 else values, dtype=np.float64)


def grid_axes(parameter: SweptParameter) -> list[np.ndarray]:
    """The values of a grid distribution per component (one axis each); its points are the
    axes crossed, the last component varying fastest."""
    grid = parameter.distribution
    assert isinstance(grid, Grid)
    size = parameter.size
    if grid.values is not None:
        if len(grid.values) not in (1, size):
            raise ValueError(f"values has {len(grid.values)} rows; the value has {size} component(s): give 1 or {size}")
        return [np.array(row, dtype=np.float64) for row in (grid.values * size if len(grid.values) == 1 else grid.values)]
    starts = _broadcast(grid.start, size, "start")  # type: ignore[arg-type]
    stops = _broadcast(grid.stop, size, "stop")  # type: ignore[arg-type]
    return [np.linspace(a, b, grid.num) for a, b in zip(starts, stops, strict=True)]  # type: ignore[arg-type]


def grid_count(parameter: SweptParameter) -> int:
    """The number of points of a grid distribution: its axes' lengths multiplied (a Python int)."""
    return math.prod(len(axis) for axis in grid_axes(parameter))


def check_samplable(parameter: SweptParameter) -> None:
    """Raise ValueError if the distribution does not fit the value's components."""
    distribution, size = parameter.distribution, parameter.size
    if isinstance(distribution, Uniform):
        _broadcast(distribution.low, size, "low")
        _broadcast(distribution.high, size, "high")
    elif isinstance(distribution, Normal):
        _broadcast(distribution.mean, size, "mean")
        _broadcast(distribution.std, size, "std")
    else:
        grid_axes(parameter)


def sample_range(parameter: SweptParameter) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of what can be drawn (for checks): [low, high], the grid's extremes, or mean +- 3 std."""
    distribution, size = parameter.distribution, parameter.size
    if isinstance(distribution, Uniform):
        return _broadcast(distribution.low, size, "low"), _broadcast(distribution.high, size, "high")
    if isinstance(distribution, Normal):
        mean, std = _broadcast(distribution.mean, size, "mean"), _broadcast(distribution.std, size, "std")
        return mean - 3 * std, mean + 3 * std
    axes = grid_axes(parameter)
    return np.array([axis.min() for axis in axes]), np.array([axis.max() for axis in axes])


def range_end_names(parameter: SweptParameter) -> tuple[str, str]:
    """What the two bounds of `sample_range` are, in words, for messages."""
    distribution = parameter.distribution
    if isinstance(distribution, Grid):
        return "the smallest value of its grid", "the largest value of its grid"
    if isinstance(distribution, Normal):
        return "its mean - 3 std", "its mean + 3 std"
    return "the low end of its distribution", "the high end of its distribution"


def draw(parameter: SweptParameter, generator: np.random.Generator, count: int) -> np.ndarray:
    """`count` values of the parameter from `generator`, shape (count, size): uniform or
    normal draws, or for a grid its points picked at random."""
    distribution, size = parameter.distribution, parameter.size
    if isinstance(distribution, Uniform):
        low, high = _broadcast(distribution.low, size, "low"), _broadcast(distribution.high, size, "high")
        return low + (high - low) * generator.random((count, size))
    if isinstance(distribution, Normal):
        mean, std = _broadcast(distribution.mean, size, "mean"), _broadcast(distribution.std, size, "std")
        return mean + std * generator.standard_normal((count, size))
    axes = grid_axes(parameter)
    total = grid_count(parameter)
    if total >= 2**63:
        raise ConfigurationError(f"{parameter.path}: a grid of {total:,} points is too large to draw from; give fewer values")
    picked = np.unravel_index(generator.integers(total, size=count), [len(axis) for axis in axes])
    return np.column_stack([axis[index] for axis, index in zip(axes, picked, strict=True)])


def _block(parameter: SweptParameter, seed: int, block: int) -> np.ndarray:
    return draw(parameter, np.random.default_rng([seed, zlib.crc32(parameter.path.encode("utf-8")), block]), BLOCK)


def _random(parameter: SweptParameter, seed: int, start: int, stop: int) -> np.ndarray:
    first, last = start // BLOCK, (stop - 1) // BLOCK
    drawn = np.concatenate([_block(parameter, seed, block) for block in range(first, last + 1)])
    return drawn[start - first * BLOCK : stop - first * BLOCK]


def grid_size(parameters: list[SweptParameter]) -> int:
    """G: the number of points of all grids crossed (1 without grids), a Python int."""
    return math.prod(grid_count(p) for p in parameters if isinstance(p.distribution, Grid))


def sample(parameters: list[SweptParameter], seed: int, start: int, stop: int) -> np.ndarray:
    """The values of trajectories start..stop-1, one column per component of each parameter
    (G must fit an int64: `Study` refuses more grid points than trajectories allowed)."""
    axes = [grid_axes(p) if isinstance(p.distribution, Grid) else [] for p in parameters]
    lengths = [len(axis) for per_parameter in axes for axis in per_parameter]
    index = np.arange(start, stop, dtype=np.int64) % math.prod(lengths)
    cells = iter(np.unravel_index(index, lengths) if lengths else ())
    columns = []
    for parameter, per_parameter in zip(parameters, axes, strict=True):
        if isinstance(parameter.distribution, Grid):
            columns.append(np.column_stack([axis[next(cells)] for axis in per_parameter]))
        else:
            columns.append(_random(parameter, seed, start, stop))
    return np.ascontiguousarray(np.hstack(columns)) if columns else np.empty((stop - start, 0))

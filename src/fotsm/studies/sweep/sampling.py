"""Every trajectory's parameters, drawn from the distributions of a [sweep] table.

- Grids are crossed: a vector's components, then the grids of all parameters, in the order
  the file gives them. Trajectory i takes grid point i mod G, which spreads the N trajectories
  over the G grid points as evenly as possible: each gets floor(N / G) of them, and the first
  N mod G points one more.
- Random draws are made in blocks of `BLOCK` trajectories, each block from its own generator
  seeded by (seed, the parameter's path, the block's number): trajectory i's values depend
  on the file and the seed only, not on how the trajectories are split into tasks, nor on
  which other parameters are swept.
"""

from __future__ import annotations

import itertools
import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np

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


def grid_points(parameter: SweptParameter) -> np.ndarray:
    """The points of a grid distribution, shape (G, size): the components' grids crossed."""
    grid = parameter.distribution
    assert isinstance(grid, Grid)
    size = parameter.size
    if grid.values is not None:
        if len(grid.values) not in (1, size):
            raise ValueError(f"values has {len(grid.values)} rows; the value has {size} component(s): give 1 or {size}")
        axes = [np.array(row) for row in (grid.values * size if len(grid.values) == 1 else grid.values)]
    else:
        starts = _broadcast(grid.start, size, "start")  # type: ignore[arg-type]
        stops = _broadcast(grid.stop, size, "stop")  # type: ignore[arg-type]
        axes = [np.linspace(a, b, grid.num) for a, b in zip(starts, stops, strict=True)]  # type: ignore[arg-type]
    return np.array(list(itertools.product(*axes)), dtype=np.float64).reshape(-1, size)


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
        grid_points(parameter)


def sample_range(parameter: SweptParameter) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of what can be drawn (for checks): [low, high], the grid's extremes, or mean +- 3 std."""
    distribution, size = parameter.distribution, parameter.size
    if isinstance(distribution, Uniform):
        return _broadcast(distribution.low, size, "low"), _broadcast(distribution.high, size, "high")
    if isinstance(distribution, Normal):
        mean, std = _broadcast(distribution.mean, size, "mean"), _broadcast(distribution.std, size, "std")
        return mean - 3 * std, mean + 3 * std
    points = grid_points(parameter)
    return points.min(axis=0), points.max(axis=0)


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
    points = grid_points(parameter)
    return points[generator.integers(len(points), size=count)]


def _block(parameter: SweptParameter, seed: int, block: int) -> np.ndarray:
    return draw(parameter, np.random.default_rng([seed, zlib.crc32(parameter.path.encode("utf-8")), block]), BLOCK)


def _random(parameter: SweptParameter, seed: int, start: int, stop: int) -> np.ndarray:
    first, last = start // BLOCK, (stop - 1) // BLOCK
    drawn = np.concatenate([_block(parameter, seed, block) for block in range(first, last + 1)])
    return drawn[start - first * BLOCK : stop - first * BLOCK]


def grid_size(parameters: list[SweptParameter]) -> int:
    """G: the number of points of all grids crossed (1 without grids)."""
    return int(np.prod([len(grid_points(p)) for p in parameters if isinstance(p.distribution, Grid)], dtype=np.int64))


def sample(parameters: list[SweptParameter], seed: int, start: int, stop: int) -> np.ndarray:
    """The values of trajectories start..stop-1, one column per component of each parameter."""
    grids = [grid_points(p) for p in parameters if isinstance(p.distribution, Grid)]
    sizes = [len(points) for points in grids]
    index = np.arange(start, stop) % int(np.prod(sizes, dtype=np.int64))
    grid_index = np.unravel_index(index, sizes) if sizes else ()
    columns, g = [], 0
    for parameter in parameters:
        if isinstance(parameter.distribution, Grid):
            columns.append(grids[g][grid_index[g]])
            g += 1
        else:
            columns.append(_random(parameter, seed, start, stop))
    return np.ascontiguousarray(np.hstack(columns)) if columns else np.empty((stop - start, 0))

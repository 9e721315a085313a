"""The search space of a tune: the free parameters of [tune.free], as optuna's distributions and
as the controller parameters they stand for.

A vector parameter (the manifold's `poles`, giving beta by Eq. (2)) is one optuna parameter per
component, `poles_1 .. poles_n`, each with its own bounds. A free parameter replaces the file's
value of the same name and of its alternative form, as the kind declares it (`poles` replaces
`beta`, or a surface's `c`; `alpha` replaces `alphas`); everything else in [controller] stays as
the file gives it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import optuna

from fotsm.errors import ConfigurationError
from fotsm.files.experiment_schema import FreeParameter, TuneTable


@dataclass(frozen=True)
class Dimension:
    """One optuna parameter: a free parameter, or one component of a free vector."""

    name: str
    low: float
    high: float
    log: bool

    def distribution(self) -> optuna.distributions.FloatDistribution:
        """optuna's distribution of this dimension."""
        return optuna.distributions.FloatDistribution(self.low, self.high, log=self.log)

    def midpoint(self) -> float:
        """The middle of the range on its scale (the geometric mean on a log scale)."""
        return math.sqrt(self.low * self.high) if self.log else 0.5 * (self.low + self.high)

    def contains(self, value: float) -> bool:
        """Whether `value` lies within the bounds."""
        return self.low <= value <= self.high


@dataclass(frozen=True)
class Free:
    """A free controller parameter: its name, whether it is a vector, and its dimensions."""

    name: str
    vector: bool
    dimensions: tuple[Dimension, ...]

    def value(self, values: list[float]) -> Any:
        """The controller parameter for the dimensions' values: a number or a list."""
        return list(values) if self.vector else values[0]


def _component_bounds(name: str, bounds: list[float], size: int, which: str) -> list[float]:
    if len(bounds) not in (1, size):
        raise ConfigurationError(
            f"tune.free.{name}.{which} has {len(bounds)} entries; {name} has {size} component(s): give 1 or {size}"
        )
    return bounds * size if len(bounds) == 1 else bounds


def _size(name: str, table: FreeParameter, given: Mapping[str, Any], alternative: str | None) -> tuple[bool, int]:
    """Whether the parameter is a vector, and its number of components: those of the file's value
    (or of its `alternative` form), else of the bounds."""
    for key in (name, alternative):
        if key is not None and isinstance(given.get(key), list):
            return True, len(given[key])
    widest = max(len(table.low), len(table.high))
    return widest > 1, widest


def _free(name: str, table: FreeParameter, given: Mapping[str, Any], alternative: str | None) -> Free:
    vector, size = _size(name, table, given, alternative)
    lows = _component_bounds(name, table.low, size, "low")
    highs = _component_bounds(name, table.high, size, "high")
    log = table.scale == "log"
    if not vector:
        return Free(name, False, (Dimension(name, lows[0], highs[0], log),))
    return Free(
        name, True, tuple(Dimension(f"{name}_{i + 1}", lo, hi, log) for i, (lo, hi) in enumerate(zip(lows, highs, strict=True)))
    )


class SearchSpace:
    """The free parameters of a [tune] table, sized against the controller's parameters `given`
    (the file's [controller] and [network] values); `alternatives` maps a parameter to the other
    form of the same thing (`ControllerKind.alternatives`)."""

    def __init__(self, tune: TuneTable, given: Mapping[str, Any], alternatives: Mapping[str, str]) -> None:
        self.free = tuple(_free(name, table, given, alternatives.get(name)) for name, table in tune.free.items())
        self.dimensions = tuple(d for free in self.free for d in free.dimensions)
        self.replaced = tuple(alternatives[f.name] for f in self.free if f.name in alternatives)

    def distributions(self) -> dict[str, optuna.distributions.BaseDistribution]:
        """optuna's distributions, one per dimension."""
        return {d.name: d.distribution() for d in self.dimensions}

    def overrides(self, params: Mapping[str, float]) -> dict[str, Any]:
        """The controller parameters of a candidate given by its optuna parameters."""
        return {free.name: free.value([float(params[d.name]) for d in free.dimensions]) for free in self.free}

    def midpoint(self) -> dict[str, Any]:
        """The controller parameters at the middle of every range."""
        return self.overrides({d.name: d.midpoint() for d in self.dimensions})

    def ends(self) -> list[tuple[str, str, dict[str, Any]]]:
        """For each free parameter and each end of its range: (name, 'low' or 'high', the
        controller parameters there with the others at their midpoints)."""
        middle = {d.name: d.midpoint() for d in self.dimensions}
        found = []
        for free in self.free:
            for end in ("low", "high"):
                params = {**middle, **{d.name: getattr(d, end) for d in free.dimensions}}
                found.append((free.name, end, self.overrides(params)))
        return found

    def params_of(self, values: Mapping[str, Any]) -> dict[str, float] | None:
        """The optuna parameters of controller parameters `values`, or None if some free
        parameter is missing from them, is not real, or lies outside its bounds."""
        params: dict[str, float] = {}
        for free in self.free:
            value = values.get(free.name)
            components = value if free.vector else [value]
            if not isinstance(components, list) or len(components) != len(free.dimensions):
                return None
            for dimension, component in zip(free.dimensions, components, strict=True):
                if not isinstance(component, int | float) or not dimension.contains(float(component)):
                    return None
                params[dimension.name] = float(component)
        return params

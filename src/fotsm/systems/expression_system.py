"""The chain of integrators of Eq. (1) with f, d and b written as text, for experiment files:

$$\\dot x_i = x_{i+1}\\ (i < n),\\qquad \\dot x_n = f(x,t) + d(x,t) + b(x,t)\\,u,$$

each an expression of x1..xn, t and named parameters (see `fotsm.systems.expressions`). The
parameters are the plant's `params` vector, so a sweep varies them per trajectory without
compiling anything again.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from fotsm._validation import MAX_ORDER, format_array, name_mapping, positive_int, real_number
from fotsm.errors import ConfigurationError
from fotsm.kernels.functions import scalar_function
from fotsm.systems.base import Plant, require_parameters
from fotsm.systems.expressions import Expression, check_parameter_name, parse_expression
from fotsm.systems.generated import compile_chain, compile_scalar, compile_shared_advance

PARTS = ("f", "d", "b")


class ExpressionSystem(Plant):
    """Eq. (1) of order n with f, d and b given as expressions (text, or numbers).

    `parameters` are named constants the expressions may use. `f`, `d` and `b` (attributes)
    are the parts at the nominal parameter values, as functions of (t, x): what a model-based
    controller is given as its model. `field` prefixes the names in error messages.
    """

    def __init__(
        self,
        order: int,
        f: str | float = 0.0,
        d: str | float = 0.0,
        b: str | float = 1.0,
        parameters: Mapping[str, float] | None = None,
        *,
        name: str | None = None,
        field: str = "system",
    ) -> None:
        n = positive_int(f"{field}.order", order, maximum=MAX_ORDER)
        given = name_mapping(f"{field}.parameters", parameters or {})
        names = tuple(check_parameter_name(f"{field}.parameters", key, n) for key in given)
        values = self._values(given, field)
        sources = {"f": f, "d": d, "b": b}
        parts = {part: parse_expression(f"{field}.{part}", sources[part], n, names) for part in PARTS}
        for key in names:
            if not any(expression.uses(key) for expression in parts.values()):
                raise ConfigurationError(
                    f"{field}.parameters.{key} is not used by f, d or b; use it in an expression or remove it"
                )
        rhs, advance, self._kernels = compile_chain(n, parts)
        self.order = n
        self.expressions: dict[str, Expression] = parts
        self.parameter_names = names
        self.field = field
        super().__init__(
            rhs=rhs,
            advance=advance,
            params=np.array(values, dtype=np.float64),
            state_names=[f"x{i}" for i in range(1, n + 1)],
            input_names=["u"],
            name=name or f"x{n}' = {parts['f'].text} + {parts['d'].text} + ({parts['b'].text}) u",
        )
        self.f, self.d, self.b = (scalar_function(part, compile_scalar(parts[part], values)) for part in PARTS)

    @property
    def parameter_columns(self) -> Mapping[str, tuple[int, ...]]:
        """[system.parameters] by name: entry i of `params` is the i-th parameter given."""
        return {name: (i,) for i, name in enumerate(self.parameter_names)}

    @staticmethod
    def _values(given: Mapping[str, float], field: str) -> list[float]:
        """The parameters' values, each a finite real number."""
        return [real_number(f"{field}.parameters.{key}", value) for key, value in given.items()]

    def check_parameters(self, values: Mapping[str, float]) -> None:
        """Refuse values `with_parameters` refuses (a name it does not have, a value not finite)."""
        require_parameters(self, values, f"{self.field}.parameters")
        self._values(values, self.field)

    def with_parameters(self, values: Mapping[str, float]) -> ExpressionSystem:
        """The same expressions with some parameters' values changed."""
        require_parameters(self, values, f"{self.field}.parameters")
        given = {**dict(zip(self.parameter_names, self.params.tolist(), strict=True)), **values}
        texts = {part: self.expressions[part].text for part in PARTS}
        return ExpressionSystem(self.order, **texts, parameters=given, name=self.name, field=self.field)

    @functools.cached_property
    def shared_advance(self) -> Any:
        """The block integrator whose rows share d, when d reads no state (compiled, or loaded
        from the cache, on first use); else None."""
        return compile_shared_advance(self.order, self.expressions)

    def check(self, t: float, x: np.ndarray) -> None:
        state = np.ascontiguousarray(x, dtype=np.float64)
        for part in PARTS:
            value = float(self._kernels[part](float(t), state, self.params))
            if not math.isfinite(value):
                raise ConfigurationError(
                    f"{self.field}.{part} = {self.expressions[part].text!r} is {value} at t = {t:g}, x = {format_array(state)}"
                )

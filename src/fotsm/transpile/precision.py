"""The arithmetic of the emitted C: double, or single (float arithmetic and float functions).

C code is written from templates in which `$real` is the floating type, `${p}` the prefix of
every exported name, `$sin`, `$exp`, ... the math functions of that type (`sinf`, `expf`, ...
in single precision) and `$one`, `$zero`, `$half` the constants; numbers of the design are
written by `Precision.literal` (a `f` suffix in single precision), so that single-precision
code does no double arithmetic and compiles cleanly under `-Wdouble-promotion`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from string import Template

from fotsm.errors import ConfigurationError

#: The <math.h> functions the templates and the expression printer call.
MATH_FUNCTIONS = (
    "sin",
    "cos",
    "tan",
    "asin",
    "acos",
    "atan",
    "atan2",
    "sinh",
    "cosh",
    "tanh",
    "exp",
    "log",
    "log10",
    "sqrt",
    "fabs",
    "pow",
)


@dataclass(frozen=True)
class Precision:
    """One C floating type: its name, its literal suffix and its math functions' suffix."""

    name: str
    ctype: str
    suffix: str

    def literal(self, value: float) -> str:
        """`value` as a C literal that reads back exactly in double (repr is the shortest
        round-tripping form), with the suffix of the type."""
        number = float(value)
        if not math.isfinite(number):
            raise ConfigurationError(f"a C constant must be finite; got {number}")
        text = repr(number)
        if "e" not in text and "." not in text:
            text += ".0"
        return text + self.suffix

    def literals(self, values: Iterable[float]) -> str:
        """Comma-separated literals, for an initialiser list."""
        return ", ".join(self.literal(v) for v in values)

    def function(self, name: str) -> str:
        """The <math.h> function `name` of this type (sinf for sin in single precision)."""
        if name not in MATH_FUNCTIONS:
            raise AssertionError(f"not a math function of the templates: {name}")
        return name + self.suffix

    def render(self, template: str, prefix: str, **values: str) -> str:
        """`template` with the type, the prefix, the math functions and `values` filled in."""
        mapping = {name: self.function(name) for name in MATH_FUNCTIONS}
        mapping.update(
            real=f"{prefix}_real",
            p=prefix,
            ctype=self.ctype,
            one=self.literal(1.0),
            zero=self.literal(0.0),
            half=self.literal(0.5),
            **values,
        )
        return Template(template).substitute(mapping)


DOUBLE = Precision("double", "double", "")
SINGLE = Precision("single", "float", "f")
PRECISIONS = {p.name: p for p in (DOUBLE, SINGLE)}


def precision_named(name: str) -> Precision:
    """The precision called `name` ("double" or "single")."""
    if name not in PRECISIONS:
        raise ConfigurationError(f"precision must be one of {', '.join(PRECISIONS)}; got {name!r}")
    return PRECISIONS[name]

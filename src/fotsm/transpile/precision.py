"""The floating type of the generated C: double, or single (float arithmetic, the float libm
functions `expf`, `powf`, ..., and `f` literals, so that single-precision code does no double
arithmetic and compiles cleanly under `-Wdouble-promotion`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from fotsm.errors import ConfigurationError


@dataclass(frozen=True)
class Precision:
    """One C floating type: its name, its C type and its libm and literal suffix."""

    name: str
    ctype: str
    suffix: str

    def literal(self, value: float) -> str:
        """`value` as a C literal that reads back exactly in double (repr is the shortest
        round-tripping form), with the suffix of the type."""
        number = float(value)
        if not math.isfinite(number):
            raise ConfigurationError(f"a C literal must be finite; got {number}")
        text = repr(number)
        if "e" not in text and "." not in text:
            text += ".0"
        return text + self.suffix


DOUBLE = Precision("double", "double", "")
SINGLE = Precision("single", "float", "f")
PRECISIONS = {p.name: p for p in (DOUBLE, SINGLE)}


def precision_named(name: str) -> Precision:
    """The precision called `name` ("double" or "single")."""
    if name not in PRECISIONS:
        raise ConfigurationError(f"precision must be one of {', '.join(PRECISIONS)}; got {name!r}")
    return PRECISIONS[name]

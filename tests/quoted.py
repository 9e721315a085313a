"""A number a page quotes against the number a command gives: equal to the digits the page
shows (half a unit of its last digit: "1.462" admits 1.4615 to 1.4625, "7.9e-06" 7.85e-06 to
7.95e-06), and a table cell against a printed cell: the same words, the same numbers so."""

from __future__ import annotations

import re
from decimal import Decimal

NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e[+-]?\d+)?")


def half_unit(quoted: str) -> float:
    """Half a unit of the last digit `quoted` shows."""
    exponent = Decimal(quoted).as_tuple().exponent
    return 0.5 * 10.0 ** int(exponent)  # type: ignore[arg-type]


def assert_quoted(quoted: str, measured: float, what: str) -> None:
    """`measured`, shown to the digits of `quoted`, is `quoted`."""
    assert abs(float(quoted) - measured) <= half_unit(quoted) * (1 + 1e-9), f"{what}: the page says {quoted}, measured {measured}"


def assert_cells_match(quoted: str, printed: str, what: str) -> None:
    """A page's cell against the cell the command prints: the same words, the same numbers to
    the digits the page shows."""
    quoted_numbers, printed_numbers = NUMBER.findall(quoted), NUMBER.findall(printed)
    assert NUMBER.sub("#", quoted) == NUMBER.sub("#", printed), (
        f"{what}: the page says {quoted!r}, the command prints {printed!r}"
    )
    for a, b in zip(quoted_numbers, printed_numbers, strict=True):
        assert_quoted(a, float(b), what)

"""Times as every output shows them: a number, or "not reached" (null in JSON).

A time that was not reached (`fotsm.metrics.online.NOT_REACHED`) reads the same in every
table (`fotsm reproduce`, `compare`, `run`, `run manipulator`, sweep summaries and rows) and
is null in every JSON record (`fotsm._io.finite_or_none`).
"""

from __future__ import annotations

import math

#: How a time that was not reached reads in a table.
NOT_REACHED_TEXT = "not reached"


def format_time(value: float | None, unit: str = " s") -> str:
    """A time for a table, to the millisecond, or "not reached"."""
    return NOT_REACHED_TEXT if value is None or not math.isfinite(value) else f"{value:.3f}{unit}"

"""The statuses that compiled laws and engines return instead of raising, with their meanings.

Compiled code cannot raise an error that names a value in the user's terms, so it stops and
returns a `Status` with the sample index; Python turns it into a `FotsmError`
(`SampledController.explain`, `simulate`), and sweeps record its `outcome`. `Status` is an
`IntEnum`: compiled code compares and returns its members as integers.
"""

from __future__ import annotations

from enum import IntEnum


class Status(IntEnum):
    """Why a law or a run stopped (OK: it did not)."""

    #: the status of a sweep trajectory whose parameters the controller refused (never run)
    INVALID_PARAMETERS = -1
    OK = 0
    #: the law's input (measured state, or a model value) is NaN or infinite
    NONFINITE_INPUT = 1
    #: a law that divides by b(x, t) met b = 0
    SINGULAR_INPUT_GAIN = 2
    #: the computed control is NaN or infinite
    NONFINITE_CONTROL = 3
    #: the plant state became NaN or infinite during integration
    NONFINITE_STATE = 4
    #: the plant state left the divergence bound
    DIVERGED = 5

    @property
    def outcome(self) -> str:
        """A short text for tables and result files ("ok", "diverged", ...)."""
        return OUTCOMES[self]

    @property
    def diverged(self) -> bool:
        """Whether the plant's state was lost (non-finite or beyond the bound)."""
        return self in (Status.NONFINITE_STATE, Status.DIVERGED)


OUTCOMES = {
    Status.INVALID_PARAMETERS: "invalid parameters",
    Status.OK: "ok",
    Status.NONFINITE_INPUT: "non-finite input",
    Status.SINGULAR_INPUT_GAIN: "singular input gain",
    Status.NONFINITE_CONTROL: "non-finite control",
    Status.NONFINITE_STATE: "non-finite state",
    Status.DIVERGED: "diverged",
}

#: The statuses as plain integers, for compiled code: numba types an IntEnum member as an enum,
#: and a law that returned one would hand Python a boxed `Status` object at every call (an
#: allocation per `step()`). Kernels return these; Python reads them back as `Status(code)`.
OK = int(Status.OK)
NONFINITE_INPUT = int(Status.NONFINITE_INPUT)
SINGULAR_INPUT_GAIN = int(Status.SINGULAR_INPUT_GAIN)
NONFINITE_CONTROL = int(Status.NONFINITE_CONTROL)
NONFINITE_STATE = int(Status.NONFINITE_STATE)
DIVERGED = int(Status.DIVERGED)

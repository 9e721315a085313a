"""Exceptions and warnings of fotsm.

Every error a user can cause is a `FotsmError`; its message names the bad value and what is
allowed, in one line, so that the CLI can print it as it is and exit with code 2.
"""

from __future__ import annotations


class FotsmError(Exception):
    """Base class of every error fotsm raises on purpose."""


class ConfigurationError(FotsmError, ValueError):
    """A parameter, argument or configuration value is not allowed."""


class ControllerFileError(ConfigurationError):
    """A controller file cannot be read, or does not fit the controller it is loaded into."""


class OutputError(FotsmError, OSError):
    """Results cannot be written: the output folder cannot be created or written to."""


class TranspileError(ConfigurationError):
    """A function cannot be translated to C: the message names the function, its file and line,
    the construct and why (`fotsm.transpile`)."""


class NotHurwitzError(ConfigurationError):
    """The manifold gains beta do not give a Hurwitz polynomial (Eq. 2)."""


class SimulationError(FotsmError, RuntimeError):
    """A simulation stopped: the state diverged, or a value became non-finite.

    `t` is the time of the last sample reached and `x` the last state, so that the failing
    run can be examined or rerun up to that point; `status` is the status code of the law or
    the run that stopped (`fotsm.kernels.status.Status`), when one did.
    """

    def __init__(self, message: str, *, t: float, x: object, status: int | None = None) -> None:
        super().__init__(message)
        self.t = t
        self.x = x
        self.status = status


class DivergenceError(SimulationError):
    """The state left the divergence bound."""


class NonFiniteError(SimulationError):
    """A state, a model value or the control became NaN or infinite."""


class SingularInputGainError(SimulationError):
    """The model-based law (6) met b(x, t) = 0 and cannot divide by it."""


class FotsmWarning(UserWarning):
    """Base class of the warnings fotsm issues."""


class AdmissibilityWarning(FotsmWarning):
    """A manifold exponent alpha lies outside the admissible range found for its beta."""


class NumbaVersionWarning(FotsmWarning):
    """The installed numba is outside the versions fotsm's compile options were tested with."""


class PerformanceWarning(FotsmWarning):
    """A user function could not be compiled: the slower Python engine runs it."""

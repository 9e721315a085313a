"""The continuous-time plant: `rhs(t, x, u, params, dx)`, python-control's (t, x, u, params).

A plant gives the engine a right-hand side, compiled when numba can, with its parameter
vector. `dynamics()` is its checked public form; `integrate()` advances it over one sample
with the input held, by the same RK4 kernel as the engine.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numba import njit

from fotsm._validation import float_array, format_array, positive, positive_int, real_number, vector
from fotsm.errors import ConfigurationError, NonFiniteError
from fotsm.kernels.jit import ADVANCE_SIGNATURE, JIT_OPTIONS, SHARED_ADVANCE_SIGNATURE, interpreted, is_compiled, try_compile
from fotsm.kernels.rk4 import rk4_sample


@functools.lru_cache(maxsize=256)
def sample_integrator(rhs: Callable[..., None]) -> Callable[..., None]:
    """`advance(t, x, u, params, Ts, substeps, stages)`: RK4 over one sample around `rhs`.

    Compiled with the plant's rhs inlined into the RK4 stages when rhs is compiled (one call
    per sample for the engine, instead of four through a pointer); otherwise the interpreted
    twin of the same kernel.
    """
    if not is_compiled(rhs):
        python_rk4_sample = interpreted(rk4_sample)

        def advance_python(t, x, u, params, Ts, substeps, stages):  # type: ignore[no-untyped-def]
            python_rk4_sample(rhs, t, x, u, params, Ts, substeps, stages)

        return advance_python

    def advance(t, x, u, params, Ts, substeps, stages):  # type: ignore[no-untyped-def]
        rk4_sample(rhs, t, x, u, params, Ts, substeps, stages)

    return try_compile(advance, ADVANCE_SIGNATURE, "the plant's sample integrator", glue=True)


def share_nothing(t, X, U, P, first, Ts, substeps, stages, table, running):  # type: ignore[no-untyped-def]
    """The `shared_advance` slot of the batch kernel for a plant whose rows share nothing (the
    kernel then moves each row by the plant's `advance`): never called."""


@functools.cache
def no_shared_advance() -> Callable[..., None]:
    """`share_nothing`, compiled (cached on disk)."""
    return njit(SHARED_ADVANCE_SIGNATURE, **JIT_OPTIONS)(share_nothing)


@runtime_checkable
class PlantLike(Protocol):
    """What the engine, `simulate` and `check_plant` use of a plant; `Plant` has all of it.
    A plant of one's own subclasses `Plant`, or provides every member here."""

    rhs: Callable[..., None]
    advance: Callable[..., None]
    params: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    name: str

    @property
    def n_states(self) -> int: ...

    @property
    def n_inputs(self) -> int: ...

    def dynamics(self, t: float, x: Any, u: Any) -> np.ndarray: ...

    def integrate(self, t: float, x: Any, u: Any, Ts: float, substeps: int = 1) -> np.ndarray: ...

    def check(self, t: float, x: np.ndarray) -> None: ...


@runtime_checkable
class NamedParameters(Protocol):
    """A plant some of whose `params` entries have names: a sweep (and so a tune) varies them
    per trajectory in the batch kernel's rows of `params`, with nothing compiled again."""

    @property
    def parameter_columns(self) -> Mapping[str, tuple[int, ...]]:
        """Each name's entries of `params`: a name sets one or several (a length and the
        centre of mass that moves with it), all to the same value."""
        ...

    def with_parameters(self, values: Mapping[str, float]) -> Any:
        """The plant built anew with these named parameters (checked as its constructor checks them)."""
        ...


def parameter_columns(plant: object) -> Mapping[str, tuple[int, ...]]:
    """The named entries of `plant`'s params (`NamedParameters`); none for a plant without them."""
    return plant.parameter_columns if isinstance(plant, NamedParameters) else {}


def parameter_entries(plant: object, name: str, where: str) -> tuple[int, ...]:
    """The entries of `plant`'s params that the parameter `name` sets, or an error naming the
    plant (`where`) and the names it has."""
    columns = parameter_columns(plant)
    if name not in columns:
        raise ConfigurationError(f"{where} has no parameter {name!r}; its parameters: {', '.join(columns) or 'none'}")
    return columns[name]


def require_parameters(plant: object, values: Mapping[str, float], where: str) -> None:
    """Refuse a name among `values` that `plant` does not have (see `parameter_entries`)."""
    for name in values:
        parameter_entries(plant, name, where)


class Plant:
    """Base of the plants of fotsm.

    Subclasses pass their right-hand side `rhs(t, x, u, params, dx)` (compiled or not), its
    `params`, and the names of states and inputs; `advance` integrates it over one sample (made
    by `sample_integrator(rhs)` unless the subclass gives its own, e.g. one cached on disk).
    """

    def __init__(
        self,
        *,
        rhs: Callable[..., None],
        params: np.ndarray,
        state_names: Sequence[str],
        input_names: Sequence[str],
        name: str,
        advance: Callable[..., None] | None = None,
    ) -> None:
        self.rhs = rhs
        self.advance = sample_integrator(rhs) if advance is None else advance
        self._stages = np.empty((5, len(state_names)))
        self.params = np.ascontiguousarray(params, dtype=np.float64)
        self.state_names = tuple(state_names)
        self.input_names = tuple(input_names)
        self.name = name

    @property
    def n_states(self) -> int:
        """The number of states."""
        return len(self.state_names)

    @property
    def n_inputs(self) -> int:
        """The number of inputs."""
        return len(self.input_names)

    @property
    def shared_advance(self) -> Callable[..., None] | None:
        """The plant's block integrator, when the rows of a block of trajectories can share
        work (`fotsm.kernels.jit.SHARED_ADVANCE_SIGNATURE`); None: the batch kernel moves each
        row by `advance`."""
        return None

    @property
    def parameter_columns(self) -> Mapping[str, tuple[int, ...]]:
        """The named entries of `params` (`NamedParameters`): none unless a subclass names them."""
        return {}

    @property
    def rhs_kernel(self) -> tuple[Callable[..., None], int]:
        """(kernel, scratch size): the right-hand side for generated code (`fotsm.transpile`),
        which allocates nothing: `rhs` itself (size 0), or for a plant whose rhs needs scratch
        of its own, a kernel `(t, x, u, params, dx, scratch)` whose scratch of that size the
        caller provides, computing the same bits as `rhs`."""
        return self.rhs, 0

    def with_parameters(self, values: Mapping[str, float]) -> Any:
        """The plant with these named parameters (`NamedParameters`); a plant without names
        takes none."""
        require_parameters(self, values, f"the plant {self.name!r}")
        return self

    @property
    def compiled(self) -> bool:
        """Whether the right-hand side is compiled (else the Python engine runs this plant)."""
        return is_compiled(self.rhs)

    def dynamics(self, t: float, x: Any, u: Any) -> np.ndarray:
        """$\\dot x = \\mathrm{rhs}(t, x, u)$, with x and u checked."""
        state = vector("x", x, self.n_states)
        inputs = vector("u", np.atleast_1d(u), self.n_inputs)
        dx = np.empty(self.n_states)
        self.rhs(real_number("t", t), state, inputs, self.params, dx)
        return dx

    def integrate(self, t: float, x: Any, u: Any, Ts: float, substeps: int = 1) -> np.ndarray:
        """x at t + Ts from x at t, with u held: RK4 in `substeps` steps (the engine's kernel).

        Returns a new array; x is not modified. Cheap enough for a Python loop (about 1 us).
        """
        state = float_array("x", x, (self.n_states,), "the plant's states").copy()
        inputs = float_array("u", u, (self.n_inputs,), "the plant's inputs")
        period, steps = positive("Ts", Ts), positive_int("substeps", substeps)
        self.advance(real_number("t", t), state, inputs, self.params, period, steps, self._stages)
        if not math.isfinite(state.sum()):
            raise NonFiniteError(
                f"the state became non-finite over [{t:g}, {t + Ts:g}] s from x = {format_array(x)}, u = {format_array(u)}",
                t=float(t),
                x=np.array(x, dtype=np.float64),
            )
        return state

    def check(self, t: float, x: np.ndarray) -> None:
        """Raise a `ConfigurationError` naming the part of the plant that fails at (t, x).

        The engine calls it before a run, and again at the last finite state when the state
        becomes non-finite, to say which user function returned NaN.
        """

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}, n_states={self.n_states}, n_inputs={self.n_inputs})"

"""The discrete-time controller: one compiled law, run from Python by `step()` and by the engine.

A controller is a discrete-time system with sample period Ts (python-control's `dt = Ts`): at
each sample $t_k$ it reads the measured state $x_k$ and returns $u_k$, held until $t_{k+1}$.
Its law is a compiled kernel of signature `law(t, z, params, state, work, u, log) -> status`
that updates `state` in place. `step()` calls that kernel; so does the engine's compiled loop.
There is no second implementation to drift from the first.

`z` is the law's input: the measured state, followed by whatever the controller knows besides
it (its model f and b, a reference), which its `prepare(t, x, params, z)` function writes.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple, Protocol, runtime_checkable

import numpy as np

from fotsm._validation import float_array, format_array, positive, real_number, vector
from fotsm.errors import (
    ConfigurationError,
    FotsmError,
    NonFiniteError,
    SingularInputGainError,
)
from fotsm.kernels.status import Status


@dataclass(frozen=True)
class LawParts:
    """What the engine needs of a controller: the compiled law and its arrays.

    `prepare` is None when the law reads the measured state as it is (z = x). `state_names`
    names the entries of the state (`state0`, `state1`, ... when not given), for
    python-control systems and controller files; `param_names` those of `params` (`param0`,
    ... when not given: see `Layout.names`), for C export's tables of tunable gains.
    """

    law: Callable[..., int]
    params: np.ndarray
    initial_state: np.ndarray
    work_size: int
    log_names: tuple[str, ...]
    n_inputs: int
    prepare: Callable[..., None] | None
    prepare_params: np.ndarray
    z_size: int
    state_names: tuple[str, ...] = ()
    param_names: tuple[str, ...] = ()


class Evaluation(NamedTuple):
    """One sample of a law evaluated on copies (`SampledController.evaluate`)."""

    u: np.ndarray
    state: np.ndarray
    log: np.ndarray


@runtime_checkable
class ControllerLike(Protocol):
    """What the engine, `simulate` and `check_controller` use of a controller;
    `SampledController` has all of it."""

    Ts: float
    n_states: int

    @property
    def n_inputs(self) -> int: ...

    def law_parts(self) -> LawParts: ...

    def step(self, t: float, x: Any) -> Any: ...

    def reset(self) -> None: ...

    def replace(self, **changes: Any) -> ControllerLike: ...

    def explain(self, status: int, t: float, x: np.ndarray, z: np.ndarray) -> FotsmError: ...


class SampledController:
    """Base of every controller of fotsm: `reset()`, `step(t, x) -> u`, and the engine's parts.

    Subclasses build the law's arrays from their design parameters and pass them here, with
    `config`, the keyword arguments that rebuild them (for `replace`).
    """

    #: What the controller must know besides the measured state ("model", "bounds", ...).
    needs: ClassVar[tuple[str, ...]] = ()
    #: The law named in errors, e.g. when it meets b(x, t) = 0 and cannot divide by it.
    law_name: ClassVar[str] = "the model-based law (6)"

    def __init__(
        self,
        *,
        Ts: float,
        n_states: int,
        parts: LawParts,
        config: dict[str, Any],
    ) -> None:
        self.Ts = positive("Ts", Ts)
        self.n_states = n_states
        self._parts = parts
        if parts.state_names and len(parts.state_names) != parts.initial_state.size:
            raise ConfigurationError(
                f"state_names must name the {parts.initial_state.size} state entries; got {len(parts.state_names)}"
            )
        if parts.param_names and len(parts.param_names) != parts.params.size:
            raise ConfigurationError(f"param_names must name the {parts.params.size} parameters; got {len(parts.param_names)}")
        self._config = dict(config)
        self._state = parts.initial_state.copy()
        self._work = np.zeros(parts.work_size)
        self._z = np.zeros(parts.z_size)
        self._u = np.zeros(parts.n_inputs)
        self._log = np.full(len(parts.log_names), np.nan)
        self._shape = (n_states,)

    @property
    def n_inputs(self) -> int:
        """The number of plant inputs the controller drives."""
        return self._parts.n_inputs

    @property
    def state_names(self) -> tuple[str, ...]:
        """The names of the entries of the internal state (see `state`)."""
        given = self._parts.state_names
        return given if given else tuple(f"state{i}" for i in range(self._parts.initial_state.size))

    @property
    def log_names(self) -> tuple[str, ...]:
        """The names of the signals the law logs at each sample (s first)."""
        return self._parts.log_names

    def law_parts(self) -> LawParts:
        """The compiled law and its arrays, for the engine (which copies the initial state)."""
        return self._parts

    def reset(self) -> None:
        """Return to the initial state (weights, integrator or filter, derivative memory)."""
        self._state[:] = self._parts.initial_state
        self._log[:] = np.nan

    def step(self, t: float, x: Any) -> Any:
        """The control $u_k$ for the measured state `x` at sample time `t`; advances the state.

        Returns a float for a single-input plant, else the controller's own output array
        (overwritten at the next call: copy it to keep it). Allocates nothing when x is a
        float64 array and the controller is compiled.
        """
        measured = float_array("x", x, self._shape, "the plant's measured states")
        parts = self._parts
        time = t if type(t) is float and math.isfinite(t) else real_number("t", t)
        if parts.prepare is None:
            z = measured
        else:
            z = self._z
            parts.prepare(time, measured, parts.prepare_params, z)
        status = parts.law(time, z, parts.params, self._state, self._work, self._u, self._log)
        if status:
            raise self.explain(status, time, measured, z)
        return self._u[0] if self._u.size == 1 else self._u

    def evaluate(self, t: float, x: Any, state: Any) -> Evaluation:
        """One sample as a pure function of (t, x, state): u_k, the next state and the logged
        signals, from the controller state `state` given; neither it nor the controller's own
        state changes.

        For simulators that keep the state themselves, such as python-control's update and
        output functions (`fotsm.interop.control`). It runs `step()` on a detached copy of the
        controller, so allocates new arrays at every call.
        """
        detached = copy.copy(self)
        detached._state = self._checked_state(state).copy()
        detached._work = np.zeros_like(self._work)
        detached._z = np.zeros_like(self._z)
        detached._u = np.zeros_like(self._u)
        detached._log = np.full_like(self._log, np.nan)
        detached.step(t, x)
        return Evaluation(detached._u, detached._state, detached._log)

    def signal(self, name: str) -> float:
        """The last logged value of the signal `name` (see `log_names`); NaN before any step."""
        if name not in self.log_names:
            raise ConfigurationError(f"signal must be one of {', '.join(self.log_names)}; got {name!r}")
        return float(self._log[self.log_names.index(name)])

    @property
    def s(self) -> float:
        """The sliding variable at the last sample."""
        return self.signal("s")

    @property
    def state(self) -> np.ndarray:
        """A copy of the controller's internal state vector."""
        return self._state.copy()

    @state.setter
    def state(self, value: Any) -> None:
        """Set the internal state (one saved earlier, of the same size and layout)."""
        self._state[:] = self._checked_state(value)

    def _checked_state(self, value: Any) -> np.ndarray:
        """`value` as a state of this controller (empty for a law without state)."""
        size = self._parts.initial_state.size
        return vector("state", value, size) if size or np.size(value) else np.zeros(0)

    @property
    def config(self) -> dict[str, Any]:
        """The design parameters: the constructor's keyword arguments (a copy), as `replace` takes them."""
        return dict(self._config)

    def replace(self, **changes: Any) -> SampledController:
        """A new controller (in its initial state) with some design parameters changed."""
        unknown = set(changes) - set(self._config)
        if unknown:
            raise ConfigurationError(
                f"unknown parameter(s) {', '.join(sorted(unknown))} for {type(self).__name__}; "
                f"allowed: {', '.join(sorted(self._config))}"
            )
        return type(self)(**{**self._config, **changes})

    def with_law_params(self, params: Any) -> SampledController:
        """A copy that runs the same law on other packed parameters (of the same size), in this
        controller's state: for variants its design parameters do not express (C export's
        `--frozen`: the weights' adaptation rate 0)."""
        twin = copy.copy(self)
        twin._parts = dataclasses.replace(self._parts, params=vector("params", params, self._parts.params.size).copy())
        twin._state = self._state.copy()
        twin._work = np.zeros_like(self._work)
        twin._z = np.zeros_like(self._z)
        twin._u = self._u.copy()
        twin._log = self._log.copy()
        return twin

    def with_sample_period(self, Ts: float) -> SampledController:
        """The same design at another sample period."""
        return self if float(Ts) == self.Ts else self.replace(Ts=Ts)

    def explain(self, status: int, t: float, x: np.ndarray, z: np.ndarray) -> FotsmError:
        """The error for a status returned by the law at time t with measured state x."""
        where = f"at t = {t:.6g} s, x = {format_array(x)}"
        if status == Status.NONFINITE_INPUT:
            extra = self._describe_knowledge(z)
            return NonFiniteError(f"the controller's input is not finite {where}{extra}", t=t, x=x.copy(), status=status)
        if status == Status.SINGULAR_INPUT_GAIN:
            return SingularInputGainError(
                f"b(t, x) = 0 {where}: {self.law_name} divides by b, which must not vanish",
                t=t,
                x=x.copy(),
                status=status,
            )
        return NonFiniteError(f"the control became non-finite {where}", t=t, x=x.copy(), status=status)

    def _describe_knowledge(self, z: np.ndarray) -> str:
        """Names the model values in z, for error messages (none by default)."""
        return ""

    def __repr__(self) -> str:
        shown = ", ".join(f"{k}={v!r}" for k, v in self._config.items())
        return f"{type(self).__name__}({shown})"

"""Signals of time with exact derivatives: references to track, and disturbances.

A `Signal` is a sum of terms, each one of

- a constant $c$;
- an exponential $a e^{\\lambda t}$;
- a sinusoid $A \\sin(\\omega t + \\varphi)$;
- a smooth move by $\\Delta$ from time $t_0$ over a duration $T$, the minimum-jerk quintic
  $\\Delta\\,p(\\tau)$, $p(\\tau) = 10\\tau^3 - 15\\tau^4 + 6\\tau^5$, $\\tau = (t - t_0)/T$ clipped to
  [0, 1] (position, velocity and acceleration continuous; Flash and Hogan 1985).

Every derivative of every term is known in closed form, so a reference gives its derivatives
up to any plant order without differencing. A `SignalVector` holds one signal per joint (or per
input); its packed form is read by compiled kernels (`signal_derivative`), so that a controller's
`prepare` and a plant's right-hand side evaluate the very same signal as Python does.

    >>> q_d = feng_reference()            # Feng, Yu, Man (2002): the two-link benchmark paths
    >>> float(q_d.evaluate(0.0)[0]), float(q_d.evaluate(0.0, order=1)[1])
    (0.2, 0.0)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from numbers import Real

import numpy as np
from numba import types

from fotsm._validation import non_negative, positive, positive_int, real_number, vector
from fotsm.errors import ConfigurationError
from fotsm.kernels.jit import I8, VECTOR, compiled, kernel
from fotsm.kernels.layout import Block, Layout

CONSTANT, EXPONENTIAL, SINUSOID, MOVE = 0, 1, 2, 3
#: One packed term: its kind and three coefficients (as in `Signal`).
TERM = Layout("kind", "a", "b", "c")
TERM_KIND, TERM_A, TERM_B, TERM_C = TERM.offsets("kind", "a", "b", "c")
TERM_SIZE = TERM.size
#: A packed `SignalVector`: the number of components, where each component's terms start (and
#: the last one's end), counted in terms, then the terms.
PACKED = Layout("components", blocks=(Block("starts", lambda h: int(h["components"]) + 1), Block("terms")))
V_COMPONENTS = PACKED.offset("components")
V_STARTS = PACKED.size
#: p(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, by power of tau
QUINTIC = (0.0, 0.0, 0.0, 10.0, -15.0, 6.0)


@kernel
def quintic_derivative(tau, order):  # type: ignore[no-untyped-def]
    """The `order`-th derivative of the minimum-jerk quintic p at tau in [0, 1]."""
    total = 0.0
    for power in range(order, 6):
        factor = 1.0
        for j in range(order):
            factor *= power - j
        total += QUINTIC[power] * factor * tau ** (power - order)
    return total


@kernel
def term_derivative(kind, a, b, c, t, order):  # type: ignore[no-untyped-def]
    """The `order`-th time derivative of one term at t (the coefficients as in `Signal`)."""
    if kind == CONSTANT:
        return a if order == 0 else 0.0
    if kind == EXPONENTIAL:
        return a * b**order * np.exp(b * t)
    if kind == SINUSOID:
        return a * b**order * np.sin(b * t + c + 0.5 * np.pi * order)
    tau = (t - b) / c  # MOVE: a = distance, b = start, c = duration
    if tau <= 0.0:
        return 0.0
    if tau >= 1.0:
        return a if order == 0 else 0.0
    return a * quintic_derivative(tau, order) / c**order


@kernel
def signal_derivative(t, packed, component, order):  # type: ignore[no-untyped-def]
    """The `order`-th derivative at t of component `component` of a packed `SignalVector`."""
    first = int(packed[V_STARTS + component])
    last = int(packed[V_STARTS + component + 1])
    base = V_STARTS + int(packed[V_COMPONENTS]) + 1
    total = 0.0
    for j in range(first, last):
        at = base + TERM_SIZE * j
        total += term_derivative(packed[at + TERM_KIND], packed[at + TERM_A], packed[at + TERM_B], packed[at + TERM_C], t, order)
    return total


@compiled(types.void(VECTOR, VECTOR, I8, I8, types.float64[:, ::1]))
def sample_signals(times, packed, n_components, order, out):  # type: ignore[no-untyped-def]
    """out[k, i] = the `order`-th derivative of component i at times[k]."""
    for k in range(times.size):
        for i in range(n_components):
            out[k, i] = signal_derivative(times[k], packed, i, order)


Term = tuple[int, float, float, float]


@dataclass(frozen=True)
class Signal:
    """A scalar signal of time: a sum of terms (see the module docstring). Add signals with `+`,
    scale them with `*` by a number; a number stands for a constant."""

    terms: tuple[Term, ...] = ()

    @classmethod
    def constant(cls, value: float) -> Signal:
        """The constant `value`."""
        return cls(((CONSTANT, real_number("value", value), 0.0, 0.0),))

    @classmethod
    def exponential(cls, amplitude: float, rate: float) -> Signal:
        """$a e^{\\lambda t}$ with a = `amplitude`, lambda = `rate` (1/s; negative decays)."""
        return cls(((EXPONENTIAL, real_number("amplitude", amplitude), real_number("rate", rate), 0.0),))

    @classmethod
    def sinusoid(cls, amplitude: float, omega: float, phase: float = 0.0) -> Signal:
        """$A \\sin(\\omega t + \\varphi)$, omega in rad/s; `phase` = pi/2 gives a cosine."""
        return cls(((SINUSOID, real_number("amplitude", amplitude), non_negative("omega", omega), real_number("phase", phase)),))

    @classmethod
    def move(cls, start: float, end: float, t0: float, duration: float) -> Signal:
        """From `start` (until t0) to `end` (from t0 + duration): the minimum-jerk quintic."""
        begin = real_number("start", start)
        distance = real_number("end", end) - begin
        return cls(((CONSTANT, begin, 0.0, 0.0), (MOVE, distance, real_number("t0", t0), positive("duration", duration))))

    def __add__(self, other: object) -> Signal:
        if isinstance(other, Real) and not isinstance(other, bool):
            return Signal(self.terms + Signal.constant(float(other)).terms)
        if not isinstance(other, Signal):
            return NotImplemented
        return Signal(self.terms + other.terms)

    __radd__ = __add__

    def __mul__(self, factor: object) -> Signal:
        if isinstance(factor, bool) or not isinstance(factor, Real):
            return NotImplemented
        gain = real_number("factor", factor)
        return Signal(tuple((kind, gain * a, b, c) for kind, a, b, c in self.terms))

    __rmul__ = __mul__

    def __neg__(self) -> Signal:
        return self * -1.0

    def __sub__(self, other: object) -> Signal:
        if isinstance(other, Real | Signal) and not isinstance(other, bool):
            return self + (-other)
        return NotImplemented

    def __call__(self, t: float, order: int = 0) -> float:
        """The `order`-th derivative at time t."""
        return float(SignalVector((self,)).evaluate(t, order)[0])


def as_signal(name: str, value: object) -> Signal:
    """A `Signal`, or a number as a constant one."""
    if isinstance(value, Signal):
        return value
    if isinstance(value, Real) and not isinstance(value, bool):
        return Signal.constant(float(value))
    raise ConfigurationError(f"{name} must be a Signal or a number; got {value!r}")


@dataclass(frozen=True, eq=False)
class SignalVector:
    """One `Signal` per component (joint or input), packed once for the kernels."""

    components: tuple[Signal, ...]

    def __init__(self, components: Sequence[Signal | float]) -> None:
        signals = tuple(as_signal(f"component {i + 1}", c) for i, c in enumerate(components))
        if not signals:
            raise ConfigurationError("a SignalVector needs at least one component")
        object.__setattr__(self, "components", signals)
        starts = np.cumsum([0] + [len(s.terms) for s in signals])
        terms = [float(value) for s in signals for term in s.terms for value in term]
        object.__setattr__(self, "_packed", PACKED.pack(components=len(signals), starts=starts, terms=terms))

    @classmethod
    def zeros(cls, size: int) -> SignalVector:
        """`size` components that are identically 0."""
        return cls([Signal()] * positive_int("size", size))

    @classmethod
    def sinusoids(cls, offset: object, amplitude: object, omega: object, phase: object = 0.0) -> SignalVector:
        """Component i: offset_i + amplitude_i sin(omega_i t + phase_i); numbers broadcast."""
        columns = _broadcast(offset=offset, amplitude=amplitude, omega=omega, phase=phase)
        return cls([Signal.constant(o) + Signal.sinusoid(a, w, p) for o, a, w, p in zip(*columns.values(), strict=True)])

    @classmethod
    def point_to_point(cls, start: object, end: object, t0: float, duration: float) -> SignalVector:
        """Every component from start_i to end_i by the minimum-jerk quintic over [t0, t0 + duration]."""
        columns = _broadcast(start=start, end=end)
        return cls([Signal.move(a, b, t0, duration) for a, b in zip(*columns.values(), strict=True)])

    @property
    def size(self) -> int:
        """The number of components."""
        return len(self.components)

    def packed(self) -> np.ndarray:
        """The kernel form (`PACKED`): [size, term starts (size + 1), terms (4 numbers each)]; read-only."""
        view = self._packed.view()  # type: ignore[attr-defined]
        view.setflags(write=False)
        return view

    def evaluate(self, t: float, order: int = 0) -> np.ndarray:
        """The `order`-th derivative of every component at time t."""
        return self.sample(np.array([real_number("t", t)]), order)[0]

    def sample(self, times: object, order: int = 0) -> np.ndarray:
        """The `order`-th derivative at each of `times`: shape (len(times), size)."""
        grid = vector("times", times)
        if isinstance(order, bool) or not isinstance(order, int | np.integer) or order < 0:
            raise ConfigurationError(f"order must be an integer >= 0; got {order!r}")
        out = np.empty((grid.size, self.size))
        sample_signals(grid, self._packed, self.size, int(order), out)  # type: ignore[attr-defined]
        return out

    def __repr__(self) -> str:
        return f"SignalVector(size={self.size}, terms={[len(s.terms) for s in self.components]})"


def _broadcast(**values: object) -> dict[str, np.ndarray]:
    """Numbers and equal-length sequences as columns of one length."""
    arrays = {name: np.atleast_1d(np.asarray(value, dtype=np.float64)) for name, value in values.items()}
    sizes = {a.size for a in arrays.values() if a.size != 1}
    if len(sizes) > 1 or any(a.ndim != 1 for a in arrays.values()):
        shown = ", ".join(f"{name} has {a.size}" for name, a in arrays.items())
        raise ConfigurationError(f"give numbers or sequences of one length; {shown}")
    size = sizes.pop() if sizes else 1
    for name, a in arrays.items():
        if not np.all(np.isfinite(a)):
            raise ConfigurationError(f"{name} must be finite; got {a.tolist()}")
    return {name: np.broadcast_to(a, (size,)) for name, a in arrays.items()}


def feng_reference() -> SignalVector:
    """The desired joint paths of the two-link benchmark (Feng, Yu, Man 2002):
    $q_{d1} = 1.25 - 1.4 e^{-t} + 0.35 e^{-4t}$, $q_{d2} = 1.25 + e^{-t} - 0.25 e^{-4t}$ (rad),
    which start at rest at (0.2, 2.0) and settle at (1.25, 1.25)."""
    return SignalVector(
        [
            Signal.constant(1.25) + Signal.exponential(-1.4, -1.0) + Signal.exponential(0.35, -4.0),
            Signal.constant(1.25) + Signal.exponential(1.0, -1.0) + Signal.exponential(-0.25, -4.0),
        ]
    )


def feng_disturbance() -> SignalVector:
    """The benchmark's disturbance torque (N m): $[2\\sin t + 0.5\\sin 200t,\\ \\cos 2t + 0.5\\sin 200t]$."""
    ripple = Signal.sinusoid(0.5, 200.0)
    return SignalVector([Signal.sinusoid(2.0, 1.0) + ripple, Signal.sinusoid(1.0, 2.0, 0.5 * math.pi) + ripple])


#: The built-in references by name, and the kinds of reference a mapping describes.
REFERENCES: dict[str, Callable[[], SignalVector]] = {"feng-2002": feng_reference}
REFERENCE_KINDS: dict[str, Callable[..., SignalVector]] = {
    "sinusoids": SignalVector.sinusoids,
    "point-to-point": SignalVector.point_to_point,
}


def reference_from_spec(spec: object, n_joints: int) -> SignalVector:
    """A reference of `n_joints` components from a `SignalVector`, a built-in name (`REFERENCES`)
    or a mapping, `{"kind": "sinusoids", "offset": .., "amplitude": .., "omega": .., "phase": ..}`
    or `{"kind": "point-to-point", "start": .., "end": .., "t0": .., "duration": ..}` (numbers or
    one per joint); one component stands for every joint."""
    if isinstance(spec, str):
        if spec not in REFERENCES:
            raise ConfigurationError(f"reference must be one of {', '.join(sorted(REFERENCES))} or a mapping; got {spec!r}")
        reference = REFERENCES[spec]()
    elif isinstance(spec, Mapping):
        fields = dict(spec)
        kind = fields.pop("kind", None)
        if kind not in REFERENCE_KINDS:
            raise ConfigurationError(f"reference kind must be one of {', '.join(sorted(REFERENCE_KINDS))}; got {kind!r}")
        try:
            reference = REFERENCE_KINDS[kind](**fields)
        except TypeError as error:
            raise ConfigurationError(f"reference of kind {kind!r}: {error}") from None
    elif isinstance(spec, SignalVector):
        reference = spec
    else:
        raise ConfigurationError(f"reference must be a SignalVector, a built-in name or a mapping; got {spec!r}")
    if reference.size == 1 and n_joints > 1:
        reference = SignalVector(list(reference.components) * n_joints)
    if reference.size != n_joints:
        raise ConfigurationError(f"the reference has {reference.size} components but the plant has {n_joints} joints")
    return reference

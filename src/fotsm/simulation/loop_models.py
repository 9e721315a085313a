"""What lies between the plant and the law in a real loop: the sensor and the actuator.

The ideal loop of the paper measures $x(t_k)$ exactly and applies $u_k$ at once, unlimited.
A real digital loop does neither. At each sample $t_k$ here:

- the **sensor** (`SensorModel`) measures, per state $i$,
  $\\tilde x_{k,i} = q_i\\big(x_i(t_k) + w_{k,i}\\big)$, with $w$ Gaussian of standard deviation
  $\\sigma_i$ (`noise_std`) or uniform on $[-h_i, h_i]$ (`noise_half_width`) and
  $q_i(v) = \\delta_i \\lfloor v/\\delta_i + 1/2 \\rfloor$ the mid-tread quantizer of
  resolution $\\delta_i$ (`resolution`, an encoder's $2\\pi/4096$ rad); the law reads
  $y_k = \\tilde x_{k-d}$ (`delay` d samples). Before the first measurement has arrived
  ($k < d$) the law does not run and $u_k = 0$, so a delayed loop is the undelayed one
  shifted by d samples wherever the plant does not respond to u.
- the **actuator** (`ActuatorModel`) turns the law's command $u_k$ into the input held over
  $[t_k, t_{k+1})$, per input $j$, in this order: the computation delay of a digital loop
  ($c_k = u_{k-1}$, $c_0 = 0$: u computed from sample k is applied at k + 1), the DAC's
  quantization (resolution $\\delta_j$, as above), the rate limit
  ($|v_k - v_{k-1}| \\le R_j T_s$), the saturation ($v_k \\in [u_{\\min,j}, u_{\\max,j}]$),
  and a first-order lag of time constant $\\tau_j$ sampled at Ts,
  $\\bar v_k = a_j \\bar v_{k-1} + (1 - a_j) v_k$, $a_j = e^{-T_s/\\tau_j}$ (unit DC gain; a
  convex combination of saturated values, so the limits still hold exactly). The actuator
  starts at rest ($v_{-1} = \\bar v_{-1} = 0$).

Noise is drawn by the counter-based generator Philox4x32-10 (Salmon, Moraes, Dror, Shaw,
"Parallel random numbers: as easy as 1, 2, 3", SC 2011), keyed by the seed, with the counter
(sample index, state pair, trajectory index): the draw of sample k, state i, trajectory j is a
pure function of (seed, j, k, i). The same seed gives the same run; trajectories of a sweep
get independent streams, whatever the chunks they are run in. A Gaussian is the inverse normal
distribution function of a 53-bit uniform, by P. J. Acklam's rational approximation ("An
algorithm for computing the inverse normal cumulative distribution function", 2003; relative
error below 1.2e-9): a ratio of polynomials for the central 95%, one logarithm and one square
root in the tails, three times cheaper than Box-Muller's logarithm, root, sine and cosine.

Each model packs into a flat float64 vector (`packed`) read by the kernels `measure` and
`actuate`, which the engine, the batch kernel, python-control's loop system and the
step-by-step `Sensor`/`Actuator` all call: one implementation. A model with nothing on is
`ideal`; the loops then skip it entirely, and runs are bit-identical to the ideal loop's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from fotsm._validation import float_array, format_array, non_negative, positive, positive_int, real_number
from fotsm.errors import ConfigurationError
from fotsm.kernels.jit import kernel
from fotsm.kernels.layout import Block, Layout, block_start

NOISE_NONE, NOISE_GAUSSIAN, NOISE_UNIFORM = 0, 1, 2
#: The sensor's packed parameters: a header (active, noise kind, delay, the seed's two 32-bit
#: halves, quantizing), then per state the noise level, the resolution and its reciprocal.
SENSOR = Layout(
    "active",
    "noise",
    "delay",
    "seed_low",
    "seed_high",
    "quantize",
    blocks=(Block("level", "states"), Block("resolution", "states"), Block("reciprocal", "states")),
    dimensions=("states",),
)
S_ACTIVE, S_NOISE, S_DELAY, S_SEED_LOW, S_SEED_HIGH, S_QUANTIZE = SENSOR.offsets(*SENSOR.fields)
SENSOR_BLOCKS = SENSOR.size
S_LEVEL, S_RESOLUTION, S_RECIPROCAL = SENSOR.positions("level", "resolution", "reciprocal")
#: The sensor's delay line: the slot the next measurement goes to, then d + 1 measurements.
DELAY_LINE = Layout("slot", blocks=(Block("line"),))
D_SLOT = DELAY_LINE.offset("slot")
LINE_START = DELAY_LINE.size
#: The actuator's packed parameters: a header (active, computation delay, quantizing, rate
#: limiting, saturating, lag), then per input the resolution, its reciprocal, R Ts, u_min, u_max
#: and the lag's pole a.
ACTUATOR = Layout(
    "active",
    "delay",
    "quantize",
    "rate",
    "saturate",
    "lag",
    blocks=tuple(Block(name, "inputs") for name in ("resolution", "reciprocal", "rate_step", "u_min", "u_max", "pole")),
    dimensions=("inputs",),
)
A_ACTIVE, A_DELAY, A_QUANTIZE, A_RATE, A_SATURATE, A_LAG = ACTUATOR.offsets(*ACTUATOR.fields)
ACTUATOR_BLOCKS = ACTUATOR.size
A_RESOLUTION, A_RECIPROCAL, A_RATE_STEP, A_U_MIN, A_U_MAX, A_POLE = ACTUATOR.positions(
    "resolution", "reciprocal", "rate_step", "u_min", "u_max", "pole"
)
#: The actuator's state, per input: the held command, the last output before the lag, the lag.
ACTUATOR_STATE = Layout(
    blocks=(Block("held", "inputs"), Block("output", "inputs"), Block("lag", "inputs")), dimensions=("inputs",)
)
AS_HELD, AS_OUTPUT, AS_LAG = ACTUATOR_STATE.positions("held", "output", "lag")
MAX_SEED = 2**53
MAX_DELAY = 10_000

Values = float | tuple[float, ...] | None


def _per_entry(name: str, value: Any, check: Any) -> Values:
    """A number or a sequence of numbers, each passed through `check(name, v)`, as a tuple."""
    if value is None:
        return None
    if isinstance(value, list | tuple | np.ndarray):
        if len(value) == 0:
            raise ConfigurationError(f"{name} must be a number or a non-empty list of numbers; got []")
        return tuple(check(f"{name}[{i}]", v) for i, v in enumerate(value))
    return check(name, value)


def _broadcast(name: str, value: Values, size: int, what: str) -> np.ndarray:
    """`value` as `size` numbers: one number for every entry, or exactly `size` of them."""
    if value is None:
        return np.zeros(size)
    if isinstance(value, tuple):
        if len(value) != size:
            raise ConfigurationError(f"{name} has {len(value)} entries; the plant has {size} {what}: give one number or {size}")
        return np.array(value, dtype=np.float64)
    return np.full(size, float(value))


def _resolution(name: str, value: Any) -> float:
    """One state's quantization step in a list: > 0, or 0 for a state that is not quantized."""
    step = real_number(name, value)
    if step < 0.0:
        raise ConfigurationError(f"{name} must be > 0, or 0 for a state that is not quantized; got {step:g}")
    return step


def _delay(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer | float | np.floating):
        raise ConfigurationError(f"{name} must be a whole number of samples >= 0; got {value!r}")
    if not float(value).is_integer() or not 0 <= value <= MAX_DELAY:
        raise ConfigurationError(f"{name} must be a whole number of samples in 0..{MAX_DELAY}; got {value!r}")
    return int(value)


@dataclass(frozen=True)
class SensorModel:
    """The sensor of a real loop (see the module): additive noise of standard deviation
    `noise_std` (Gaussian) or half-width `noise_half_width` (uniform), per state or one number
    for all; quantization of step `resolution` (one number for every state, or one per state,
    0 for a state that is not quantized); a measurement `delay` in samples; the noise's
    `seed`. Everything off by default (the ideal sensor)."""

    noise_std: Values = 0.0
    noise_half_width: Values = 0.0
    resolution: Values = None
    delay: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        set_field = object.__setattr__
        set_field(self, "noise_std", _per_entry("sensor.noise_std", self.noise_std, non_negative))
        set_field(self, "noise_half_width", _per_entry("sensor.noise_half_width", self.noise_half_width, non_negative))
        per_state = isinstance(self.resolution, list | tuple | np.ndarray)
        set_field(self, "resolution", _per_entry("sensor.resolution", self.resolution, _resolution if per_state else positive))
        if per_state and not _any_positive(self.resolution):
            set_field(self, "resolution", None)
        set_field(self, "delay", _delay("sensor.delay", self.delay))
        seed = self.seed
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not 0 <= seed < MAX_SEED:
            raise ConfigurationError(f"sensor.seed must be an integer in 0..2**53 - 1; got {seed!r}")
        if _any_positive(self.noise_std) and _any_positive(self.noise_half_width):
            raise ConfigurationError(
                f"sensor: give noise_std (Gaussian) or noise_half_width (uniform), not both; got "
                f"noise_std = {self.noise_std!r} and noise_half_width = {self.noise_half_width!r}"
            )

    @property
    def noise_kind(self) -> int:
        """NOISE_NONE, NOISE_GAUSSIAN or NOISE_UNIFORM."""
        if _any_positive(self.noise_std):
            return NOISE_GAUSSIAN
        return NOISE_UNIFORM if _any_positive(self.noise_half_width) else NOISE_NONE

    @property
    def ideal(self) -> bool:
        """Whether the sensor measures x exactly and at once."""
        return self.noise_kind == NOISE_NONE and self.resolution is None and self.delay == 0

    def packed(self, n_states: int) -> np.ndarray:
        """The kernel's parameters (`SENSOR`): the header, then per state the noise level, the
        resolution and its reciprocal."""
        kind = self.noise_kind
        level = self.noise_std if kind == NOISE_GAUSSIAN else self.noise_half_width
        name = "sensor.noise_std" if kind == NOISE_GAUSSIAN else "sensor.noise_half_width"
        resolution = _broadcast("sensor.resolution", self.resolution, n_states, "states")
        return SENSOR.pack(
            active=0.0 if self.ideal else 1.0,
            noise=kind,
            delay=self.delay,
            seed_low=self.seed % 2**32,
            seed_high=self.seed // 2**32,
            quantize=0.0 if self.resolution is None else 1.0,
            level=_broadcast(name, level, n_states, "states"),
            resolution=resolution,
            reciprocal=_reciprocal(resolution),
            states=n_states,
        )

    def buffer_size(self, n_states: int) -> int:
        """The entries of the delay line: its write slot, then d + 1 measurements of n states."""
        return delay_line_size(self.delay, n_states)

    def describe(self) -> str:
        """One line for reports and loop systems."""
        if self.ideal:
            return "ideal sensor"
        parts = []
        if self.noise_kind == NOISE_GAUSSIAN:
            parts.append(f"Gaussian noise std {self.noise_std}")
        elif self.noise_kind == NOISE_UNIFORM:
            parts.append(f"uniform noise half-width {self.noise_half_width}")
        if self.resolution is not None:
            parts.append(f"quantization {self.resolution}")
        if self.delay:
            parts.append(f"delay {self.delay} samples")
        return "sensor: " + ", ".join(parts) + (f" (seed {self.seed})" if self.noise_kind else "")


def delay_line_size(delay: int, n_states: int) -> int:
    """The entries of a delay line of `delay` samples (`DELAY_LINE`): its write slot, then
    d + 1 measurements; none without a delay."""
    return LINE_START + (delay + 1) * n_states if delay else 0


def actuator_state_size(n_inputs: int) -> int:
    """The entries of the actuator's state (`ACTUATOR_STATE`) for `n_inputs` inputs."""
    return ACTUATOR_STATE.length(inputs=n_inputs)


def _reciprocal(values: np.ndarray) -> np.ndarray:
    """1 / v where v > 0, else 0."""
    return np.divide(1.0, values, out=np.zeros_like(values), where=values > 0)


def _any_positive(value: Values) -> bool:
    if value is None:
        return False
    return any(v > 0 for v in value) if isinstance(value, tuple) else value > 0


@dataclass(frozen=True)
class ActuatorModel:
    """The actuator of a real loop (see the module), per input or one number for all:
    saturation to [-u_max, u_max], or to [u_min, u_max] when `u_min` is given; a `rate_limit`
    (units of u per second); the DAC's `resolution`; a first-order lag of `time_constant`
    seconds (0: none); and `computation_delay` (u from sample k applied at k + 1). Everything
    off by default (the ideal actuator)."""

    u_max: Values = None
    u_min: Values = None
    rate_limit: Values = None
    resolution: Values = None
    time_constant: Values = None
    computation_delay: bool = False

    def __post_init__(self) -> None:
        set_field = object.__setattr__
        if self.u_min is None:
            set_field(self, "u_max", _per_entry("actuator.u_max", self.u_max, positive))
        else:
            if self.u_max is None:
                raise ConfigurationError(f"actuator.u_min = {self.u_min!r} needs u_max too: the limits are [u_min, u_max]")
            set_field(self, "u_min", _per_entry("actuator.u_min", self.u_min, real_number))
            set_field(self, "u_max", _per_entry("actuator.u_max", self.u_max, real_number))
            low, high = np.broadcast_arrays(np.array(self.u_min, dtype=float), np.array(self.u_max, dtype=float))
            if low.shape != high.shape or np.any(low >= high):
                raise ConfigurationError(
                    f"actuator limits must be ordered u_min < u_max; got u_min = {format_array(low)}, u_max = {format_array(high)}"
                )
        set_field(self, "rate_limit", _per_entry("actuator.rate_limit", self.rate_limit, positive))
        set_field(self, "resolution", _per_entry("actuator.resolution", self.resolution, positive))
        set_field(self, "time_constant", _per_entry("actuator.time_constant", self.time_constant, non_negative))
        if not isinstance(self.computation_delay, bool | np.bool_):
            raise ConfigurationError(f"actuator.computation_delay must be true or false; got {self.computation_delay!r}")

    @property
    def ideal(self) -> bool:
        """Whether the actuator applies u at once, unlimited."""
        lag = self.time_constant is not None and _any_positive(self.time_constant)
        limited = (self.u_max, self.rate_limit, self.resolution)
        return not lag and all(v is None for v in limited) and not self.computation_delay

    def limits(self, n_inputs: int) -> tuple[np.ndarray, np.ndarray]:
        """(u_min, u_max) per input; infinite where there is no saturation."""
        if self.u_max is None:
            return np.full(n_inputs, -np.inf), np.full(n_inputs, np.inf)
        high = _broadcast("actuator.u_max", self.u_max, n_inputs, "inputs")
        low = -high if self.u_min is None else _broadcast("actuator.u_min", self.u_min, n_inputs, "inputs")
        return low, high

    def packed(self, n_inputs: int, Ts: float) -> np.ndarray:
        """The kernel's parameters at sample period Ts (`ACTUATOR`): the header, then per input
        the resolution, its reciprocal, R Ts, u_min, u_max and the lag's pole a."""
        period = positive("Ts", Ts)
        tau = _broadcast("actuator.time_constant", self.time_constant, n_inputs, "inputs")
        low, high = self.limits(n_inputs)
        resolution = _broadcast("actuator.resolution", self.resolution, n_inputs, "inputs")
        return ACTUATOR.pack(
            active=0.0 if self.ideal else 1.0,
            delay=float(bool(self.computation_delay)),
            quantize=float(self.resolution is not None),
            rate=float(self.rate_limit is not None),
            saturate=float(self.u_max is not None),
            lag=float(bool(np.any(tau > 0))),
            resolution=resolution,
            reciprocal=_reciprocal(resolution),
            rate_step=period * _broadcast("actuator.rate_limit", self.rate_limit, n_inputs, "inputs"),
            u_min=low,
            u_max=high,
            pole=np.array([math.exp(-period / value) if value > 0 else 0.0 for value in tau]),
            inputs=n_inputs,
        )

    def describe(self) -> str:
        """One line for reports and loop systems."""
        if self.ideal:
            return "ideal actuator"
        parts = []
        if self.computation_delay:
            parts.append("one-sample computation delay")
        if self.resolution is not None:
            parts.append(f"DAC resolution {self.resolution}")
        if self.rate_limit is not None:
            parts.append(f"rate limit {self.rate_limit}/s")
        if self.u_max is not None:
            parts.append(f"saturation [{'-u_max' if self.u_min is None else self.u_min}, {self.u_max}]")
        if not (self.time_constant is None or not _any_positive(self.time_constant)):
            parts.append(f"lag {self.time_constant} s")
        return "actuator: " + ", ".join(parts)


# --- Philox4x32-10 ---------------------------------------------------------------------------

MASK32 = np.uint64(0xFFFFFFFF)
SHIFT32 = np.uint64(32)
PHILOX_M0 = np.uint64(0xD2511F53)
PHILOX_M1 = np.uint64(0xCD9E8D57)
PHILOX_W0 = np.uint64(0x9E3779B9)
PHILOX_W1 = np.uint64(0xBB67AE85)
PHILOX_ROUNDS = 10
TWO_POW_26 = 67108864.0
TWO_POW_53 = 9007199254740992.0


@kernel
def philox4x32(c0, c1, c2, c3, k0, k1):  # type: ignore[no-untyped-def]
    """Philox4x32-10 of the counter (c0..c3) under the key (k0, k1), 32-bit words held in
    uint64 (every product of two words fits, so nothing overflows)."""
    for _ in range(PHILOX_ROUNDS):
        p0 = PHILOX_M0 * c0
        p1 = PHILOX_M1 * c2
        c0, c1, c2, c3 = (p1 >> SHIFT32) ^ c1 ^ k0, p1 & MASK32, (p0 >> SHIFT32) ^ c3 ^ k1, p0 & MASK32
        k0 = (k0 + PHILOX_W0) & MASK32
        k1 = (k1 + PHILOX_W1) & MASK32
    return c0, c1, c2, c3


@kernel
def uniform_pair(params, trajectory, k, pair):  # type: ignore[no-untyped-def]
    """Two uniforms on (0, 1), 53 bits each, for (sample k, state pair, trajectory)."""
    j = np.uint64(trajectory)
    r0, r1, r2, r3 = philox4x32(
        np.uint64(k) & MASK32,
        np.uint64(pair),
        j & MASK32,
        j >> SHIFT32,
        np.uint64(params[S_SEED_LOW]),
        np.uint64(params[S_SEED_HIGH]),
    )
    first = (float(r0 >> np.uint64(5)) * TWO_POW_26 + float(r1 >> np.uint64(6)) + 0.5) / TWO_POW_53
    second = (float(r2 >> np.uint64(5)) * TWO_POW_26 + float(r3 >> np.uint64(6)) + 0.5) / TWO_POW_53
    return first, second


ACKLAM_A = (
    -3.969683028665376e01,
    2.209460984245205e02,
    -2.759285104469687e02,
    1.383577518672690e02,
    -3.066479806614716e01,
    2.506628277459239e00,
)
ACKLAM_B = (-5.447609879822406e01, 1.615858368580409e02, -1.556989798598866e02, 6.680131188771972e01, -1.328068155288572e01)
ACKLAM_C = (
    -7.784894002430293e-03,
    -3.223964580411365e-01,
    -2.400758277161838e00,
    -2.549732539343734e00,
    4.374664141464968e00,
    2.938163982698783e00,
)
ACKLAM_D = (7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e00, 3.754408661907416e00)
ACKLAM_LOW = 0.02425


@kernel
def acklam_tail(q):  # type: ignore[no-untyped-def]
    """Acklam's tail ratio in q = sqrt(-2 log p)."""
    c, d = ACKLAM_C, ACKLAM_D
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) / (
        (((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0
    )


@kernel
def standard_normal(p):  # type: ignore[no-untyped-def]
    """The standard normal quantile of p in (0, 1), by Acklam's approximation."""
    if p < ACKLAM_LOW:
        return acklam_tail(np.sqrt(-2.0 * np.log(p)))
    if p > 1.0 - ACKLAM_LOW:
        return -acklam_tail(np.sqrt(-2.0 * np.log(1.0 - p)))
    a, b = ACKLAM_A, ACKLAM_B
    q = p - 0.5
    r = q * q
    return (
        (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5])
        * q
        / (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0)
    )


@kernel
def add_noise(params, trajectory, k, y):  # type: ignore[no-untyped-def]
    """y_i += w_{k,i}: Gaussian of std level_i, or uniform on [-level_i, level_i]; two draws
    per Philox block."""
    n = y.size
    gaussian = params[S_NOISE] == NOISE_GAUSSIAN
    level = block_start(SENSOR_BLOCKS, S_LEVEL, n)
    for pair in range((n + 1) // 2):
        a, b = uniform_pair(params, trajectory, k, pair)
        if gaussian:
            first, second = standard_normal(a), standard_normal(b)
        else:
            first, second = 2.0 * a - 1.0, 2.0 * b - 1.0
        i = 2 * pair
        y[i] += params[level + i] * first
        if i + 1 < n:
            y[i + 1] += params[level + i + 1] * second


@kernel
def quantize(value, resolution, reciprocal):  # type: ignore[no-untyped-def]
    """The mid-tread quantizer: resolution * floor(value / resolution + 1/2), the division
    made by the packed reciprocal."""
    return resolution * np.floor(value * reciprocal + 0.5)


@kernel
def measure(k, trajectory, x, params, buffer, y):  # type: ignore[no-untyped-def]
    """The sensor at sample k: write y = the measurement the law reads; False while the first
    (delayed) measurement has not arrived (k < d). `buffer` is the delay line."""
    n = x.size
    for i in range(n):
        y[i] = x[i]
    if params[S_NOISE] != NOISE_NONE:
        add_noise(params, trajectory, k, y)
    if params[S_QUANTIZE] != 0.0:
        resolution, reciprocal = block_start(SENSOR_BLOCKS, S_RESOLUTION, n), block_start(SENSOR_BLOCKS, S_RECIPROCAL, n)
        for i in range(n):
            if params[resolution + i] > 0.0:
                y[i] = quantize(y[i], params[resolution + i], params[reciprocal + i])
    d = int(params[S_DELAY])
    if d == 0:
        return True
    slot = 0 if k == 0 else int(buffer[D_SLOT])  # k mod (d + 1)
    written = block_start(LINE_START, slot, n)
    for i in range(n):
        buffer[written + i] = y[i]
    slot = 0 if slot == d else slot + 1  # (k - d) mod (d + 1), and k + 1 mod (d + 1)
    buffer[D_SLOT] = slot
    if k < d:
        return False
    delivered = block_start(LINE_START, slot, n)
    for i in range(n):
        y[i] = buffer[delivered + i]
    return True


@kernel
def actuator_entry(block, m, j):  # type: ignore[no-untyped-def]
    """The offset of input j's entry of the actuator's per-input block at `block` (`ACTUATOR`)."""
    return block_start(ACTUATOR_BLOCKS, block, m) + j


@kernel
def actuate(command, params, state, v):  # type: ignore[no-untyped-def]
    """The actuator at one sample: v = what the plant receives for the law's `command`
    (computation delay, DAC quantization, rate limit, saturation, lag; see the module).
    `state` holds per input the held command, the last output before the lag, and the lag."""
    m = command.size
    for j in range(m):
        c = command[j]
        held, output, lag = block_start(0, AS_HELD, m) + j, block_start(0, AS_OUTPUT, m) + j, block_start(0, AS_LAG, m) + j
        if params[A_DELAY] != 0.0:
            c, state[held] = state[held], c
        if params[A_QUANTIZE] != 0.0:
            c = quantize(c, params[actuator_entry(A_RESOLUTION, m, j)], params[actuator_entry(A_RECIPROCAL, m, j)])
        if params[A_RATE] != 0.0:
            step = params[actuator_entry(A_RATE_STEP, m, j)]
            c = min(max(c, state[output] - step), state[output] + step)
        if params[A_SATURATE] != 0.0:
            c = min(max(c, params[actuator_entry(A_U_MIN, m, j)]), params[actuator_entry(A_U_MAX, m, j)])
        state[output] = c
        if params[A_LAG] != 0.0:
            a = params[actuator_entry(A_POLE, m, j)]
            c = a * state[lag] + (1.0 - a) * c
            state[lag] = c
        v[j] = c


class Sensor:
    """A `SensorModel` sample by sample, for a loop of `step()` calls: `measure(x)` runs the
    engine's kernel on the next sample; `reset()` starts again at sample 0."""

    def __init__(self, model: SensorModel, n_states: int, trajectory: int = 0) -> None:
        if not isinstance(model, SensorModel):
            raise ConfigurationError(f"model must be a fotsm.SensorModel; got {model!r}")
        n_states = positive_int("n_states", n_states)
        self.model = model
        self.params = model.packed(n_states)
        self.trajectory = positive_int("trajectory", trajectory, minimum=0)
        self.buffer = np.zeros(max(model.buffer_size(n_states), 1))
        self.y = np.zeros(n_states)
        self.k = 0

    def reset(self) -> None:
        """Back to sample 0 (the delay line empties)."""
        self.k = 0

    def measure(self, x: Any) -> np.ndarray | None:
        """The measurement the law reads at this sample (overwritten at the next call), or None
        while the delayed measurement has not arrived."""
        state = float_array("x", x, self.y.shape, "the measured states")
        ready = measure(self.k, self.trajectory, state, self.params, self.buffer, self.y)
        self.k += 1
        return self.y if ready else None


class Actuator:
    """An `ActuatorModel` sample by sample: `apply(u)` is what the plant receives for the
    command u (the engine's kernel); `reset()` returns it to rest."""

    def __init__(self, model: ActuatorModel, n_inputs: int, Ts: float) -> None:
        if not isinstance(model, ActuatorModel):
            raise ConfigurationError(f"model must be a fotsm.ActuatorModel; got {model!r}")
        n_inputs = positive_int("n_inputs", n_inputs)
        self.model = model
        self.params = model.packed(n_inputs, Ts)
        self.state = np.zeros(actuator_state_size(n_inputs))
        self.v = np.zeros(n_inputs)

    def reset(self) -> None:
        """At rest: no held command, output 0."""
        self.state[:] = 0.0

    def apply(self, u: Any) -> Any:
        """The input the plant receives for the command u: a float for one input, else the
        actuator's own array (overwritten at the next call)."""
        command = float_array("u", u, self.v.shape, "the commanded inputs")
        actuate(command, self.params, self.state, self.v)
        return float(self.v[0]) if self.v.size == 1 else self.v

"""Anti-windup of a law's integrator under actuator saturation.

The paper's model-based law integrates u2 (Eq. 8) and its model-free law filters u (Eq. 23).
When the actuator saturates, u stops acting but the integrator (or filter) keeps moving, and
after the saturation ends the law must first unwind what it accumulated: the overshoot and slow
recovery called windup. Both laws write their output as an affine function of the integrator
state I, $u = o(I) = c + g I$ (model-based: $c = u_1/b$, $g = 1/b$, Eq. 6; model-free: c = 0,
g = 1). With $\\tilde I_k$ the law's own update of I at sample k (Euler step of Eq. 8, or the
exact filter step of Eq. 23) from $I_{k-1}$, and sat the clipping to [u_min, u_max], the
controller outputs $v_k = \\operatorname{sat}(o(I_k))$ and keeps

- **clamping** (conditional integration): $I_k = I_{k-1}$ when $o(\\tilde I_k)$ lies outside
  the limits and the update moves it further out, $g(\\tilde I_k - I_{k-1})$ of the sign of
  the violation; else $I_k = \\tilde I_k$;
- **back-calculation** (tracking): $I_k = \\tilde I_k + \\frac{T_s}{T_t}\\,
  \\frac{\\operatorname{sat}(o(\\tilde I_k)) - o(\\tilde I_k)}{g}$, which pulls the integrator
  back at the rate $1/T_t$ (the tracking time constant) until the output leaves the limit, and
  outputs $v_k = \\operatorname{sat}(o(\\tilde I_k))$.

Reference: K. J. Astrom, T. Hagglund, *Advanced PID Control*, ISA, 2006, Section 3.5
("Integrator windup": back-calculation and tracking, conditional integration); K. J. Astrom,
L. Rundqwist, "Integrator windup and how to avoid it", American Control Conference 1989.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fotsm._validation import one_of, positive, real_number
from fotsm.errors import ConfigurationError
from fotsm.kernels.jit import kernel

NO_LIMIT, CLAMPING, BACK_CALCULATION = 0, 1, 2
METHODS = {"clamping": CLAMPING, "back-calculation": BACK_CALCULATION}


@dataclass(frozen=True)
class AntiWindup:
    """The actuator's limits [-u_max, u_max] (or [u_min, u_max]) known to the law, and the
    scheme that keeps its integrator from winding up: "clamping" or "back-calculation" with
    the tracking time constant `tracking_time` (seconds; see the module)."""

    u_max: float
    u_min: float | None = None
    method: str = "back-calculation"
    tracking_time: float = 0.01

    def __post_init__(self) -> None:
        one_of("anti_windup.method", self.method, tuple(METHODS))
        positive("anti_windup.tracking_time", self.tracking_time)
        if self.u_min is None:
            positive("anti_windup.u_max", self.u_max)
        elif not real_number("anti_windup.u_min", self.u_min) < real_number("anti_windup.u_max", self.u_max):
            raise ConfigurationError(
                f"anti_windup limits must be ordered u_min < u_max; got u_min = {self.u_min:g}, u_max = {self.u_max:g}"
            )

    def packed(self, Ts: float) -> tuple[float, float, float, float]:
        """(mode, Ts / T_t, u_min, u_max) for the law."""
        low = -float(self.u_max) if self.u_min is None else float(self.u_min)
        return float(METHODS[self.method]), Ts / self.tracking_time, low, float(self.u_max)


def packed_anti_windup(anti_windup: AntiWindup | None, Ts: float) -> tuple[float, float, float, float]:
    """What the law's header holds: the scheme's `packed`, or no limit."""
    if anti_windup is None:
        return float(NO_LIMIT), 0.0, -np.inf, np.inf
    if not isinstance(anti_windup, AntiWindup):
        raise ConfigurationError(f"anti_windup must be a fotsm.AntiWindup or None; got {anti_windup!r}")
    return anti_windup.packed(Ts)


@kernel
def limit_integrator(previous, candidate, offset, slope, mode, rate, low, high):  # type: ignore[no-untyped-def]
    """(I_k, v_k) from I_{k-1} = `previous`, the law's update `candidate`, and the output
    o(I) = offset + slope I (see the module)."""
    raw = offset + slope * candidate
    limited = min(max(raw, low), high)
    if mode == CLAMPING:
        step = slope * (candidate - previous)
        if (raw > high and step > 0.0) or (raw < low and step < 0.0):
            return previous, min(max(offset + slope * previous, low), high)
        return candidate, limited
    return candidate + rate * (limited - raw) / slope, limited

"""Tracking metrics (Remark 7): what a joint-space experiment measures, per joint.

A tracking experiment on m joints (state $x = [q, \\dot q, \\dots]$, blocks of m, and a
reference $q_d(t)$) is measured by its *angle errors* $|e_i| = |q_i - q_{d,i}|$ (rad), joint by
joint: a joint's convergence time is that of $|e_i|$, and the experiment's is the largest
over its joints, $\\max_i |e_i|$ (reached only when every joint's is). The velocity errors
drive the controllers but are not what a user asks an arm to track, so no metric counts them.
`fotsm run` of a tracking file, `fotsm run manipulator` and a sweep's rows all measure this,
and so give one answer for one experiment.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np

from fotsm._io import finite_record
from fotsm.kernels.jit import kernel
from fotsm.kernels.rk4 import max_abs
from fotsm.metrics.chattering import (
    high_frequency_share,
    max_abs_control,
    total_variation_rate,
)
from fotsm.metrics.convergence import convergence_time
from fotsm.signals import SignalVector, signal_derivative

if TYPE_CHECKING:
    from fotsm.simulation.result import SimulationResult

#: What the tracking metrics measure, in words, for tables and JSON.
MEASURED = "angle error |q_i - q_d,i| (rad)"
#: The packed "reference" of an experiment without one: `error_magnitude` then measures max|x_i|.
NO_REFERENCE = np.zeros(1)


@kernel
def error_magnitude(t, x, reference):  # type: ignore[no-untyped-def]
    """What is measured at one sample: $\\max_i |x_i|$, or, with a packed reference of m > 0
    signals, the largest angle error $\\max_i |x_i - q_{d,i}(t)|$ over the first m states."""
    m = int(reference[0])
    if m == 0:
        return max_abs(x)
    peak = 0.0
    for i in range(m):
        error = x[i] - signal_derivative(t, reference, i, 0)
        if not np.isfinite(error):
            return np.inf
        peak = max(peak, abs(error))
    return peak


def angle_errors(result: SimulationResult, reference: SignalVector) -> np.ndarray:
    """$e_i = q_i - q_{d,i}$ at every sample: shape (N, m), the first m states against the reference."""
    return result.x[:, : reference.size] - reference.sample(result.t)


def angle_error_result(result: SimulationResult, reference: SignalVector) -> SimulationResult:
    """`result` with its states replaced by the angle errors e_i = q_i - q_d,i, for the metrics
    of `fotsm.metrics.summarize` and the figures."""
    names = tuple(f"e_{name}" for name in result.state_names[: reference.size])
    return result.replace(x=angle_errors(result, reference), state_names=names, reference=None)


@dataclass(frozen=True)
class JointMetrics:
    """The tracking of one joint (errors in rad, times in s, torques in N m); times are inf
    ("not reached") unless the error stays within the tolerance over the dwell of
    `fotsm.metrics.online`; NaN where there are no samples after the transient."""

    joint: int
    rms_error: float
    max_error: float
    convergence_time: float
    recovery_time: float | None
    chattering: float
    high_frequency_share: float
    max_torque: float

    def as_json(self) -> dict[str, object]:
        """JSON-ready, the metrics of the window after the transient named so in their keys:
        inf ("not reached") and NaN (no samples after the transient) become None."""
        record = finite_record(asdict(self))
        return {f"{key}_after_transient" if key in AFTER_TRANSIENT else key: value for key, value in record.items()}


#: The metrics that `joint_metrics` measures from the end of the transient on.
AFTER_TRANSIENT = ("rms_error", "max_error", "chattering", "high_frequency_share")


def joint_metrics(
    result: SimulationResult,
    reference: SignalVector,
    transient: float,
    tol: float,
    change_at: float | None = None,
) -> tuple[JointMetrics, ...]:
    """Every joint's metrics, with $e_i = q_i - q_{d,i}$ and $\\tau_i$ its torque:

    the RMS and max of |e_i| from `transient` on; the convergence time of |e_i| < tol over the
    samples before `change_at` (a payload change; all samples without one); the recovery time
    after it (from the change to its convergence time over the samples from the change on, 0 if
    it never left); the total variation of tau_i per second and its share of energy above 50 Hz
    from `transient` on; and max |tau_i|.
    """
    t = result.t
    errors = np.abs(angle_errors(result, reference))
    steady = t >= transient
    change = math.inf if change_at is None else change_at
    before, after = t < change, t >= change
    records = []
    for i in range(reference.size):
        torque = result.inputs[:, i]
        recovery = None
        if change_at is not None and np.any(after):
            recovery = max(0.0, _window_time(t[after], errors[after, i], tol) - change)
        records.append(
            JointMetrics(
                joint=i + 1,
                rms_error=float(np.sqrt(np.mean(errors[steady, i] ** 2))) if np.any(steady) else math.nan,
                max_error=float(np.max(errors[steady, i])) if np.any(steady) else math.nan,
                convergence_time=_window_time(t[before], errors[before, i], tol),
                recovery_time=recovery,
                chattering=total_variation_rate(t[steady], torque[steady]) if np.count_nonzero(steady) > 1 else math.nan,
                high_frequency_share=high_frequency_share(torque[steady], result.Ts) if np.any(steady) else math.nan,
                max_torque=max_abs_control(torque),
            )
        )
    return tuple(records)


def joint_convergence_times(
    result: SimulationResult,
    reference: SignalVector,
    tolerances: tuple[float, ...],
) -> list[dict[float, float]]:
    """Per joint, the convergence time of its angle error at each tolerance (inf: not reached)."""
    errors = np.abs(angle_errors(result, reference))
    return [{float(tol): convergence_time(result.t, errors[:, i], tol) for tol in tolerances} for i in range(reference.size)]


def _window_time(t: np.ndarray, error: np.ndarray, tol: float) -> float:
    """The convergence time of |error| < tol within the window t (not reached if empty)."""
    return convergence_time(t, error, tol) if t.size else math.inf

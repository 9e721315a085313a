"""The single-precision criterion of `fotsm export-c --verify`: how far float arithmetic may
take the C's outputs from the law's, sample by sample, derived from float's rounding.

A single-precision sample rounds its inputs to float (the time t, the measurement x and the
design's parameters p; the C's state S is float already) and the result of every operation,
each by a relative error of at most u = 2^-24 (float's unit roundoff). So its outputs (the
control u, the next state and the switching variables s) are set, not against Python's double
`step()` on the exact inputs, but against the same compiled law in double on the C's own
inputs, from the C's state before the sample:

    o = g(fl(t), fl(x), fl(p), S_C)

which propagates the rounding of the inputs through the law exactly (a sign of s that it
flips included). The arithmetic's own roundings are bounded by Wilkinson's backward-error
model: the float computation is the exact one on inputs each perturbed by at most kappa u
relatively (kappa: `ROUNDINGS`, the roundings along a path from an input to an output), then
rounded once more. To first order, for each output i,

    A_i = sum_j max(|g_i(w + h_j e_j) - o_i|, |g_i(w - h_j e_j) - o_i|) + kappa u |o_i| + kappa FLT_MIN,
    h_j = kappa u |w_j|   (the time: kappa u max(|t|, 1 s)),

over the inputs w_j that the arithmetic combines at run time (t, x and the state; the
parameters are constants of the code, rounded once, in o), each difference taken by the law
itself. The time's floor covers what a relative perturbation of t cannot: the rounding of a
reference's exponentials near t = 0 (`TIME_SCALE`). FLT_MIN, float's smallest normal number, covers results that underflow. Where a
switching variable is within its own allowance of 0 (|s| <= A_s) the roundings may flip its
sign: the two corners of the box of perturbations that move s most (every input perturbed by
h_j in the direction that raises s, and in the one that lowers it) are evaluated too, and the
largest change they make to each output is added to A_i, so that either side of the switch
is allowed.

The criterion: at every sample both refuse or both accept, and |o_C,i - o_i| <= A_i for every
output i of every good sample. A C that computes another law (a wrong constant, a wrong sign)
leaves it at once; `RoundingAgreement` names the worst sample.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numba import types

from fotsm.controllers.base import SampledController
from fotsm.kernels.jit import F8, LAW_TYPE, MATRIX, PREPARE_TYPE, VECTOR, compiled, interpreted, is_compiled, kernel
from fotsm.kernels.status import OK
from fotsm.simulation.loop import control_sample, copy_measurement

#: float's unit roundoff: rounding to float changes a value by at most this share of it.
UNIT_ROUNDOFF = 2.0**-24
#: float's smallest normal number: below it, results lose relative precision (underflow).
FLT_MIN = float(np.finfo(np.float32).tiny)
#: kappa: the roundings allowed along any path from an input to an output. The paper's
#: model-free law's longest path, from x_n to u through x_n', the features' exponentials,
#: W^T phi and the filter, takes about 20 (a libm function counts 2: glibc's float functions
#: are within 1 ulp); the manipulator's laws, with M(q) and its solve, about as many again.
ROUNDINGS = 32
#: The time is perturbed by at least kappa u times this (s): a reference's or a model's
#: exponentials e^(-lambda t), whose rounding is a time error of about u / lambda, and their
#: differences, which the backward difference divides by Ts, are covered for rates
#: lambda >= 1 / (kappa TIME_SCALE) = 1/32 per second.
TIME_SCALE = 1.0
#: The samples of one `RoundingAgreement` at most in a compiled call (bounded memory).
BLOCK = 20_000


class SteppedC(Protocol):
    """What the criterion needs of a loaded C controller (`fotsm.export.verify.CController`)."""

    @property
    def u(self) -> np.ndarray: ...

    @property
    def log(self) -> np.ndarray: ...

    def step(self, t: float, x: np.ndarray) -> int: ...

    def flat_state(self) -> np.ndarray: ...


def to_float(values: Any) -> np.ndarray:
    """`values` rounded to float (to nearest), as float64."""
    return np.asarray(values, dtype=np.float64).astype(np.float32).astype(np.float64)


@kernel
def outputs_at(controller, t, x, state, z, work, u, log, out):  # type: ignore[no-untyped-def]
    """One sample of the law from (t, x, `state`), `state` advanced in place; its outputs
    [u, the next state, the logs] into `out`; the law's status. `controller` is (prepare,
    uses_prepare, prepare_params, law, params)."""
    prepare, uses_prepare, prepare_params, law, params = controller
    status = control_sample(t, x, (uses_prepare, prepare, prepare_params, law, params, state, work, z, u, log))
    k = 0
    for block in (u, state, log):
        for value in block:
            out[k] = value
            k += 1
    return status


@kernel
def perturbed_inputs(t, x, state, offsets, xs, ss):  # type: ignore[no-untyped-def]
    """(t, x, state) plus `offsets` (one per input, t first) into xs and ss; the time."""
    for i in range(x.size):
        xs[i] = x[i] + offsets[1 + i]
    for i in range(state.size):
        ss[i] = state[i] + offsets[1 + x.size + i]
    return t + offsets[0]


@kernel
def input_scale(t, x, state, j):  # type: ignore[no-untyped-def]
    """|w_j|, the magnitude by which input j is perturbed (the time: at least `TIME_SCALE`)."""
    if j == 0:
        return max(abs(t), TIME_SCALE)
    if j <= x.size:
        return abs(x[j - 1])
    return abs(state[j - 1 - x.size])


@kernel
def widen(out, trial, extra):  # type: ignore[no-untyped-def]
    """extra_i = max(extra_i, |trial_i - out_i|)."""
    for i in range(extra.size):
        extra[i] = max(extra[i], abs(trial[i] - out[i]))


@kernel
def sample_allowance(controller, t, x, state, switching, bounds, out, allowance, scratch, directions):  # type: ignore[no-untyped-def]
    """One sample's outputs `out` and their allowance (the module's A_i); the law's status.
    `bounds` is (kappa u, kappa FLT_MIN); `scratch` holds (z, work, u, log, xs, ss, trial,
    extra, offsets); `directions` has a row per switching variable."""
    relative, floor = bounds
    z, work, u, log, xs, ss, trial, extra, offsets = scratch
    for i in range(state.size):
        ss[i] = state[i]
    status = outputs_at(controller, t, x, ss, z, work, u, log, out)
    if status != OK:
        return status
    log_start = u.size + state.size
    n_inputs = offsets.size
    for i in range(allowance.size):
        allowance[i] = relative * abs(out[i]) + floor
    for j in range(n_inputs):
        extra[:] = 0.0
        for q in range(switching.size):
            directions[q, j] = 0.0
        for sign in (1.0, -1.0):
            offsets[:] = 0.0
            offsets[j] = sign * relative * input_scale(t, x, state, j)
            tj = perturbed_inputs(t, x, state, offsets, xs, ss)
            if outputs_at(controller, tj, xs, ss, z, work, u, log, trial) != OK:
                allowance[:] = np.inf  # the law refuses within the rounding: no bound
                return OK
            widen(out, trial, extra)
            for q in range(switching.size):
                directions[q, j] += sign * (trial[log_start + switching[q]] - out[log_start + switching[q]])
        for i in range(allowance.size):
            allowance[i] += extra[i]
    extra[:] = 0.0
    for q in range(switching.size):
        if abs(out[log_start + switching[q]]) > allowance[log_start + switching[q]]:
            continue
        for sign in (1.0, -1.0):  # the corners that move s most, up and down
            for j in range(n_inputs):
                offsets[j] = sign * relative * input_scale(t, x, state, j) * np.sign(directions[q, j])
            tc = perturbed_inputs(t, x, state, offsets, xs, ss)
            if outputs_at(controller, tc, xs, ss, z, work, u, log, trial) != OK:
                allowance[:] = np.inf
                return OK
            widen(out, trial, extra)
    for i in range(allowance.size):
        allowance[i] += extra[i]
    return OK


@compiled(
    types.void(
        PREPARE_TYPE,
        types.boolean,
        VECTOR,
        LAW_TYPE,
        VECTOR,
        VECTOR,
        MATRIX,
        MATRIX,
        types.int64[::1],
        types.UniTuple(F8, 2),
        MATRIX,
        MATRIX,
        types.int64[::1],
        types.UniTuple(VECTOR, 9),
        MATRIX,
    )
)
def allowances(  # type: ignore[no-untyped-def]
    prepare,
    uses_prepare,
    prepare_params,
    law,
    params,
    times,
    measured,
    states,
    switching,
    bounds,
    out,
    allowance,
    status,
    scratch,
    directions,
):
    """`sample_allowance` of each sample k (times[k], measured[k], from states[k]) into the
    rows of `out`, `allowance` and `status`."""
    controller = (prepare, uses_prepare, prepare_params, law, params)
    for k in range(times.size):
        status[k] = sample_allowance(
            controller, times[k], measured[k], states[k], switching, bounds, out[k], allowance[k], scratch, directions
        )


@dataclass(frozen=True)
class WorstSample:
    """The sample whose output came nearest its allowance (or went furthest past it)."""

    index: int
    t: float
    output: str
    c_value: float
    python_value: float
    allowance: float

    @property
    def ratio(self) -> float:
        """|C - Python| / allowance (<= 1: within the criterion)."""
        difference = abs(self.c_value - self.python_value)
        return difference / self.allowance if self.allowance > 0 else (0.0 if difference == 0 else np.inf)

    def as_dict(self) -> dict[str, Any]:
        return {
            "sample": self.index,
            "t": self.t,
            "output": self.output,
            "c": self.c_value,
            "python": self.python_value,
            "allowance": self.allowance,
            "ratio": self.ratio,
        }

    def __str__(self) -> str:
        return (
            f"sample {self.index} (t = {self.t:.6g} s): {self.output} C {self.c_value:.9g}, Python {self.python_value:.9g}, "
            f"apart by {abs(self.c_value - self.python_value):.3g} against the rounding allowance {self.allowance:.3g} "
            f"({self.ratio:.2g} of it)"
        )


@dataclass(frozen=True)
class RoundingAgreement:
    """How the single-precision C's outputs agree with the law's on the C's own inputs (the
    module's criterion), over a run of samples."""

    samples: int
    checked: int
    refused_by_both: int
    status_mismatches: int
    beyond: int
    sign_flips: int
    worst: WorstSample | None

    precision = "single"

    @property
    def passed(self) -> bool:
        """Some sample checked, every status the same, every output within its allowance."""
        return self.checked > 0 and self.status_mismatches == 0 and self.beyond == 0

    def as_dict(self) -> dict[str, Any]:
        return {
            "precision": self.precision,
            "criterion": f"|o_C - o| <= A per output (rounding to float, kappa = {ROUNDINGS})",
            "samples": self.samples,
            "checked": self.checked,
            "non_ok_samples": self.refused_by_both,
            "status_mismatches": self.status_mismatches,
            "beyond_allowance": self.beyond,
            "sign_flips_within_allowance": self.sign_flips,
            "worst": None if self.worst is None else self.worst.as_dict(),
        }


def output_names(controller: SampledController) -> tuple[list[str], list[int]]:
    """The names of the law's outputs [u, next state, logs] and the indices the criterion
    checks: u, the state and the switching variables (the other logs are diagnostics)."""
    parts = controller.law_parts()
    inputs = [f"u[{i}]" for i in range(parts.n_inputs)]
    state = [f"state {name}" for name in controller.state_names]
    logs = [f"log {name}" for name in parts.log_names]
    checked = [*range(len(inputs) + len(state)), *(len(inputs) + len(state) + i for i in switching_slots(controller))]
    return [*inputs, *state, *logs], checked


def switching_slots(controller: SampledController) -> list[int]:
    """The logged signals that are switching variables (s, s1, s2, ...)."""
    return [
        i for i, name in enumerate(controller.law_parts().log_names) if name == "s" or (name[:1] == "s" and name[1:].isdigit())
    ]


def rounding_allowances(
    controller: SampledController, times: np.ndarray, measured: np.ndarray, states: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The law's outputs on the C's inputs and their allowances, sample by sample (rows), and
    the law's statuses: `times`, `measured` and `states` as the C had them (rounded to float)."""
    parts = controller.law_parts()
    prepare = copy_measurement if parts.prepare is None else parts.prepare
    n_samples, n_states = measured.shape
    width = parts.n_inputs + parts.initial_state.size + len(parts.log_names)
    slots = np.array(switching_slots(controller), dtype=np.int64)
    scratch = (
        np.zeros(max(parts.z_size, n_states)),
        np.zeros(parts.work_size),
        np.zeros(parts.n_inputs),
        np.zeros(len(parts.log_names)),
        np.zeros(n_states),
        np.zeros(parts.initial_state.size),
        np.zeros(width),
        np.zeros(width),
        np.zeros(1 + n_states + parts.initial_state.size),
    )
    directions = np.zeros((max(slots.size, 1), scratch[-1].size))
    out, allowance, status = np.zeros((n_samples, width)), np.zeros((n_samples, width)), np.zeros(n_samples, dtype=np.int64)
    run = allowances if all(is_compiled(f) for f in (prepare, parts.law)) else interpreted(allowances.py_func)
    run(
        prepare,
        parts.prepare is not None,
        to_float(parts.prepare_params),
        parts.law,
        to_float(parts.params),
        np.ascontiguousarray(times, dtype=np.float64),
        np.ascontiguousarray(measured, dtype=np.float64),
        np.ascontiguousarray(states, dtype=np.float64),
        slots,
        (ROUNDINGS * UNIT_ROUNDOFF, ROUNDINGS * FLT_MIN),
        out,
        allowance,
        status,
        scratch,
        directions,
    )
    return out, allowance, status


def compare_rounded(controller: SampledController, c: SteppedC, samples: Iterable[tuple[float, np.ndarray]]) -> RoundingAgreement:
    """Step the C through `samples` from its current state; check every sample against the
    law on the C's own inputs (the module's criterion)."""
    names, checked = output_names(controller)
    totals = RoundingAgreement(0, 0, 0, 0, 0, 0, None)
    block: list[tuple[float, np.ndarray]] = []
    for sample in samples:
        block.append(sample)
        if len(block) == BLOCK:
            totals = _merged(totals, _block_agreement(controller, c, block, names, checked, totals.samples))
            block = []
    if block:
        totals = _merged(totals, _block_agreement(controller, c, block, names, checked, totals.samples))
    return totals


def _block_agreement(
    controller: SampledController,
    c: SteppedC,
    block: list[tuple[float, np.ndarray]],
    names: list[str],
    checked: list[int],
    first: int,
) -> RoundingAgreement:
    n = len(block)
    times = to_float([t for t, _ in block])
    measured = to_float(np.array([x for _, x in block]).reshape(n, -1))
    states, outputs, statuses = [], [], []
    for t, x in block:
        states.append(c.flat_state())
        statuses.append(c.step(t, x))
        outputs.append(np.concatenate([c.u, c.flat_state(), c.log]))
    expected, allowance, status = rounding_allowances(controller, times, measured, np.array(states, dtype=np.float64))
    c_status = np.array(statuses)
    good = (c_status == OK) & (status == OK)
    difference = np.abs(np.array(outputs) - expected)[:, checked]
    margin = allowance[:, checked]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(difference == 0, 0.0, difference / margin)
    ratio[~good] = 0.0
    worst = None
    if np.any(good):
        k, column = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        i = checked[column]
        worst = WorstSample(
            first + int(k), float(block[k][0]), names[i], float(outputs[k][i]), float(expected[k, i]), float(allowance[k, i])
        )
    flips = 0
    for slot in switching_slots(controller):
        i = controller.law_parts().n_inputs + controller.law_parts().initial_state.size + slot
        flips += int(np.count_nonzero(good & (np.sign(np.array(outputs)[:, i]) != np.sign(expected[:, i]))))
    return RoundingAgreement(
        samples=n,
        checked=int(np.count_nonzero(good)),
        refused_by_both=int(np.count_nonzero((c_status != OK) & (c_status == status))),
        status_mismatches=int(np.count_nonzero(c_status != status)),
        beyond=int(np.count_nonzero(np.any(ratio > 1.0, axis=1))),
        sign_flips=flips,
        worst=worst,
    )


def _merged(a: RoundingAgreement, b: RoundingAgreement) -> RoundingAgreement:
    worst = max((w for w in (a.worst, b.worst) if w is not None), key=lambda w: w.ratio, default=None)
    return RoundingAgreement(
        a.samples + b.samples,
        a.checked + b.checked,
        a.refused_by_both + b.refused_by_both,
        a.status_mismatches + b.status_mismatches,
        a.beyond + b.beyond,
        a.sign_flips + b.sign_flips,
        worst,
    )

"""Many trajectories of one experiment in one compiled call, with their metrics computed online.

The batch loop runs each trajectory with the engine's own per-sample kernels
(`control_sample`, `hold_and_advance`), so a trajectory of the batch is the trajectory
`simulate` gives, sample for sample. Nothing is stored per sample: as it goes, the loop keeps
what the metrics need (the last sample outside the tolerance, the peak of max|x_i| in the
tail, the total variation and the peak of u), so memory does not grow with the horizon and a
task can run thousands of trajectories.

Per trajectory j the rows `x0s[j]`, `plant_params[j]`, `law_params[j]`, `initial_states[j]`
and `prepare_params[j]` are used; a matrix of one row serves every trajectory.
"""

from __future__ import annotations

import numpy as np
from numba import types

from fotsm.errors import ConfigurationError
from fotsm.kernels.jit import (
    ADVANCE_TYPE,
    F8,
    I8,
    LAW_TYPE,
    MATRIX,
    PREPARE_TYPE,
    VECTOR,
    compiled,
    interpreted,
    kernel,
)
from fotsm.kernels.rk4 import max_abs
from fotsm.kernels.status import Status
from fotsm.signals import SignalVector, signal_derivative
from fotsm.simulation.engine import (
    DEFAULT_DIVERGENCE_BOUND,
    PreparedRun,
    closed_loop,
    control_sample,
    hold_and_advance,
)
from fotsm.simulation.experiment import Experiment

#: The columns of `BatchRun.execute`'s result.
METRICS = ("status", "t_conv", "residual_band", "chattering", "max_abs_u", "t_end")
STATUS, T_CONV, BAND, CHATTERING, MAX_U, T_END = range(len(METRICS))


@kernel
def row(matrix, j):  # type: ignore[no-untyped-def]
    """Row j of `matrix`, or its only row."""
    return matrix[j] if matrix.shape[0] > 1 else matrix[0]


@kernel
def copy_into(target, source):  # type: ignore[no-untyped-def]
    """target = source, element by element."""
    for i in range(source.size):
        target[i] = source[i]


@kernel
def measured_magnitude(t, x, reference, reference_order):  # type: ignore[no-untyped-def]
    """max|x_i|, or, with a reference of m signals (`reference_order` > 0), the largest tracking
    error |x[k m + i] - r_i^(k)(t)| over the first `reference_order` blocks of m states."""
    if reference_order == 0:
        return max_abs(x)
    m = int(reference[0])
    peak = 0.0
    for k in range(reference_order):
        for i in range(m):
            error = x[k * m + i] - signal_derivative(t, reference, i, k)
            if not np.isfinite(error):
                return np.inf
            peak = max(peak, abs(error))
    return peak


@kernel
def trajectory_metrics(  # type: ignore[no-untyped-def]
    advance, plant_params, prepare, uses_prepare, prepare_params, law, law_params, law_state, work, z, x, u,
    u_previous, log, stages, t0, Ts, substeps, n_samples, bound, tol, tail_start, reference, reference_order, out,
):
    """Run one trajectory from the state in x and the law state in law_state; write its metrics.

    The metrics are those of `fotsm.metrics` on the stored run: the convergence time is the
    last sample time with max|x_i| >= tol (t0 if none, inf if the last), the residual band the
    peak of max|x_i| from `tail_start`, the chattering index the total variation of u per
    second; with a reference, of the tracking errors instead of x (see `measured_magnitude`).
    A run stopped early (status != OK) has t_conv = band = inf.
    """
    last_outside = -1
    band = 0.0
    variation = 0.0
    peak_u = 0.0
    status = Status.OK
    k_end = n_samples - 1
    for k in range(n_samples):
        t = t0 + k * Ts
        magnitude = measured_magnitude(t, x, reference, reference_order)
        if magnitude >= tol:
            last_outside = k
        if t >= tail_start and magnitude > band:
            band = magnitude
        status = control_sample(t, x, z, uses_prepare, prepare, prepare_params, law, law_params, law_state, work, u, log)
        if status != Status.OK:
            k_end = k
            break
        for i in range(u.size):
            peak_u = max(peak_u, abs(u[i]))
            if k > 0:
                variation += abs(u[i] - u_previous[i])
            u_previous[i] = u[i]
        if k + 1 == n_samples:
            break
        status = hold_and_advance(advance, t, x, u, plant_params, Ts, substeps, stages, bound)
        if status != Status.OK:
            k_end = k + 1
            break
    t_end = t0 + k_end * Ts
    out[STATUS] = status
    if status != Status.OK:
        out[T_CONV] = np.inf
        out[BAND] = np.inf
    elif last_outside == n_samples - 1:
        out[T_CONV] = np.inf
        out[BAND] = band
    else:
        out[T_CONV] = t0 + last_outside * Ts if last_outside >= 0 else t0
        out[BAND] = band
    duration = t_end - t0
    out[CHATTERING] = variation / duration if duration > 0 else 0.0
    out[MAX_U] = peak_u
    out[T_END] = t_end


@compiled(
    types.void(
        ADVANCE_TYPE, MATRIX, PREPARE_TYPE, types.boolean, MATRIX, LAW_TYPE, MATRIX, MATRIX, MATRIX, VECTOR, VECTOR,
        VECTOR, VECTOR, VECTOR, VECTOR, VECTOR, MATRIX, F8, F8, I8, I8, F8, F8, F8, VECTOR, I8, MATRIX,
    )
)
def batch_loop(  # type: ignore[no-untyped-def]
    advance, plant_params, prepare, uses_prepare, prepare_params, law, law_params, initial_states, x0s,
    law_state, work, z, x, u, u_previous, log, stages, t0, Ts, substeps, n_samples, bound, tol, tail_start,
    reference, reference_order, out,
):
    """Every trajectory j of x0s: from x0s[j] with the law state initial_states[j]; metrics
    into out[j] (columns `METRICS`)."""
    for j in range(x0s.shape[0]):
        copy_into(x, x0s[j])
        copy_into(law_state, row(initial_states, j))
        trajectory_metrics(
            advance, row(plant_params, j), prepare, uses_prepare, row(prepare_params, j), law, row(law_params, j),
            law_state, work, z, x, u, u_previous, log, stages, t0, Ts, substeps, n_samples, bound, tol, tail_start,
            reference, reference_order, out[j],
        )


def _rows(name: str, values: np.ndarray, width: int) -> np.ndarray:
    matrix = np.ascontiguousarray(np.atleast_2d(np.asarray(values, dtype=np.float64)))
    if matrix.shape[1] != width or matrix.shape[0] == 0:
        raise ConfigurationError(f"{name} must have rows of {width} numbers; got shape {matrix.shape}")
    return matrix


class BatchRun:
    """Many trajectories of `run` (its plant, its controller's law, its horizon) that differ
    in x0, plant parameters and law parameters; `execute` gives their metrics.

    `tolerance` sets the convergence time (max|x_i| below it from then on) and `tail` the
    share of the horizon over which the residual band is taken (as `fotsm.metrics`). Given a
    `reference` (a `SignalVector` of m signals) and its `reference_order` r, the metrics are of
    the tracking errors of the first r blocks of m states (x = [q, q', ...]) instead of x.
    """

    def __init__(
        self,
        run: Experiment,
        tolerance: float = 1e-3,
        tail: float = 0.2,
        engine: str = "auto",
        divergence_bound: float = DEFAULT_DIVERGENCE_BOUND,
        reference: SignalVector | None = None,
        reference_order: int = 0,
    ) -> None:
        if run.T < run.Ts:
            raise ConfigurationError(f"T must be at least one sample period Ts = {run.Ts:g}; got T = {run.T:g}")
        self.prepared = PreparedRun(run.replace(T=run.Ts), engine, divergence_bound)  # checks, scratch arrays
        self.run = run
        self.loop = batch_loop if self.prepared.loop is closed_loop else interpreted(batch_loop)
        self.tolerance = float(tolerance)
        self.n_samples = run.n_samples()
        t_last = run.t0 + (self.n_samples - 1) * run.Ts
        self.tail_start = run.t0 + (1.0 - min(float(tail), 1.0)) * (t_last - run.t0)
        self.u_previous = np.zeros(self.prepared.parts.n_inputs)
        if reference is None or reference_order == 0:
            self.reference, self.reference_order = np.zeros(1), 0
        elif reference.size * reference_order > run.plant.n_states:
            raise ConfigurationError(
                f"a reference of {reference.size} signals to order {reference_order} needs "
                f"{reference.size * reference_order} states; the plant has {run.plant.n_states}"
            )
        else:
            self.reference, self.reference_order = np.array(reference.packed()), int(reference_order)

    def execute(
        self,
        x0s: np.ndarray,
        plant_params: np.ndarray | None = None,
        law_params: np.ndarray | None = None,
        initial_states: np.ndarray | None = None,
        prepare_params: np.ndarray | None = None,
    ) -> np.ndarray:
        """Metrics (one row per row of x0s, columns `METRICS`); parameters default to the run's."""
        run, parts = self.run, self.prepared.parts
        starts = _rows("x0s", x0s, run.plant.n_states)
        plant = _rows("plant_params", run.plant.params if plant_params is None else plant_params, run.plant.params.size)
        law = _rows("law_params", parts.params if law_params is None else law_params, parts.params.size)
        states = _rows("initial_states", parts.initial_state if initial_states is None else initial_states, parts.initial_state.size)
        prepared = _rows("prepare_params", parts.prepare_params if prepare_params is None else prepare_params, parts.prepare_params.size)
        out = np.empty((starts.shape[0], len(METRICS)))
        x, u, log, stages = self.prepared.scratch
        self.loop(
            run.plant.advance, plant, self.prepared.prepare, parts.prepare is not None, prepared, parts.law, law, states,
            starts, self.prepared.state, self.prepared.work, self.prepared.z, x, u, self.u_previous, log, stages,
            run.t0, run.Ts, run.substeps, self.n_samples, self.prepared.bound, self.tolerance, self.tail_start,
            self.reference, self.reference_order, out,
        )
        return out

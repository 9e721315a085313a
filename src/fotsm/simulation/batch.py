"""Many trajectories of one experiment in one compiled call, with their metrics computed online.

The batch loop runs each trajectory with the engine's own per-sample kernels
(`control_sample`, `hold_and_advance`), so a trajectory of the batch is the trajectory
`simulate` gives, sample for sample. Nothing is stored per sample: as it goes, the loop keeps
what the metrics need (the last sample outside the tolerance, the peak of max|x_i| in the
tail, the total variation and the peak of u) by the per-sample updates of
`fotsm.metrics.online`, which the array functions of `fotsm.metrics` run over a stored run: so
memory does not grow with the horizon, a task can run thousands of trajectories, and a row
has the very floats `fotsm.metrics.summarize` gives for the same trajectory.

Per trajectory j the rows `x0s[j]`, `plant_params[j]`, `law_params[j]`, `initial_states[j]`,
`prepare_params[j]`, `sensor_params[j]` and `actuator_params[j]` are used; a matrix of one row
serves every trajectory. `trajectories[j]` keys trajectory j's sensor noise (its index in a
sweep), so that its noise does not depend on the batch it runs in. The metrics are those of the
true state and of the input the plant received (the actuator's output).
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
from fotsm.kernels.status import OK
from fotsm.metrics.online import (
    NOT_REACHED,
    NOT_REACHED_SAMPLE,
    note_input,
    note_outside,
    note_tail_peak,
    per_second,
    settled_sample,
    tail_start,
)
from fotsm.metrics.tracking import NO_REFERENCE, error_magnitude
from fotsm.signals import SignalVector
from fotsm.simulation.engine import (
    DEFAULT_DIVERGENCE_BOUND,
    PreparedRun,
    closed_loop,
    hold_and_advance,
    loop_control,
)
from fotsm.simulation.experiment import Experiment
from fotsm.simulation.loop_models import A_ACTIVE, S_ACTIVE, S_DELAY, delay_line_size

#: The columns of `BatchRun.execute`'s result.
METRICS = ("status", "t_conv", "residual_band", "chattering", "max_abs_u", "t_end", "energy")
STATUS, T_CONV, BAND, CHATTERING, MAX_U, T_END, ENERGY = range(len(METRICS))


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
def trajectory_metrics(  # type: ignore[no-untyped-def]
    advance,
    plant_params,
    prepare,
    uses_prepare,
    prepare_params,
    law,
    law_params,
    law_state,
    work,
    z,
    x,
    u,
    u_previous,
    log,
    stages,
    t0,
    Ts,
    substeps,
    n_samples,
    bound,
    tol,
    tail_start,
    reference,
    out,
    trajectory,
    loop_models,
):
    """Run one trajectory from the state in x and the law state in law_state; write its metrics.

    The metrics are those of `fotsm.metrics` on the stored run, by the same per-sample updates
    (`fotsm.metrics.online`): the convergence time (the last sample time with a magnitude >= tol,
    t0 if none, inf, "not reached", unless it then stays within tol over the dwell), the
    residual band (the peak magnitude from `tail_start`) and the chattering index (the total
    variation of u per second), of max|x_i| or, with a reference, of the angle errors
    (`fotsm.metrics.tracking.error_magnitude`). The control energy $\\int u^T u\\,dt$ (u held
    over each sample) is summed sample by sample, so it equals `fotsm.metrics.control_energy`
    (a pairwise sum) to rounding. A run stopped early (status != OK) has t_conv = band = inf.
    `loop_models` is (sensor params, delay line, measurement, actuator params, actuator state,
    actuator output); `trajectory` keys the sensor's noise.
    """
    sensor_params, sensor_buffer, measured, actuator_params, actuator_state, applied = loop_models
    seen = x if sensor_params[S_ACTIVE] == 0.0 else measured
    held = u if actuator_params[A_ACTIVE] == 0.0 else applied
    for i in range(actuator_state.size):
        actuator_state[i] = 0.0
    last_outside = -1
    band = 0.0
    variation = 0.0
    peak_u = 0.0
    energy = 0.0
    status = OK
    k_end = n_samples - 1
    for k in range(n_samples):
        t = t0 + k * Ts
        magnitude = error_magnitude(t, x, reference)
        last_outside = note_outside(last_outside, k, magnitude, tol)
        band = note_tail_peak(band, t, tail_start, magnitude)
        status = loop_control(
            k,
            t,
            trajectory,
            x,
            seen,
            sensor_params,
            sensor_buffer,
            uses_prepare,
            prepare,
            prepare_params,
            law,
            law_params,
            law_state,
            work,
            z,
            u,
            log,
            actuator_params,
            actuator_state,
            held,
        )
        if status != OK:
            k_end = k
            break
        variation, peak_u = note_input(variation, peak_u, k, held, u_previous)
        if k + 1 == n_samples:
            break
        for i in range(held.size):
            energy += held[i] * held[i] * Ts
        status = hold_and_advance(advance, t, x, held, plant_params, Ts, substeps, stages, bound)
        if status != OK:
            k_end = k + 1
            break
    t_end = t0 + k_end * Ts
    out[STATUS] = status
    if status != OK:
        out[T_CONV] = NOT_REACHED
        out[BAND] = np.inf
    else:
        settled = settled_sample(last_outside, n_samples)
        out[T_CONV] = NOT_REACHED if settled == NOT_REACHED_SAMPLE else t0 + settled * Ts
        out[BAND] = band
    out[CHATTERING] = per_second(variation, t_end - t0)
    out[MAX_U] = peak_u
    out[T_END] = t_end
    out[ENERGY] = energy


@compiled(
    types.void(
        ADVANCE_TYPE,
        MATRIX,
        PREPARE_TYPE,
        types.boolean,
        MATRIX,
        LAW_TYPE,
        MATRIX,
        MATRIX,
        MATRIX,
        VECTOR,
        VECTOR,
        VECTOR,
        VECTOR,
        VECTOR,
        VECTOR,
        VECTOR,
        MATRIX,
        F8,
        F8,
        I8,
        I8,
        F8,
        F8,
        F8,
        VECTOR,
        MATRIX,
        types.int64[::1],
        MATRIX,
        VECTOR,
        VECTOR,
        MATRIX,
        VECTOR,
        VECTOR,
    )
)
def batch_loop(  # type: ignore[no-untyped-def]
    advance,
    plant_params,
    prepare,
    uses_prepare,
    prepare_params,
    law,
    law_params,
    initial_states,
    x0s,
    law_state,
    work,
    z,
    x,
    u,
    u_previous,
    log,
    stages,
    t0,
    Ts,
    substeps,
    n_samples,
    bound,
    tol,
    tail_start,
    reference,
    out,
    trajectories,
    sensor_params,
    sensor_buffer,
    measured,
    actuator_params,
    actuator_state,
    applied,
):
    """Every trajectory j of x0s: from x0s[j] with the law state initial_states[j]; metrics
    into out[j] (columns `METRICS`)."""
    for j in range(x0s.shape[0]):
        copy_into(x, x0s[j])
        copy_into(law_state, row(initial_states, j))
        trajectory_metrics(
            advance,
            row(plant_params, j),
            prepare,
            uses_prepare,
            row(prepare_params, j),
            law,
            row(law_params, j),
            law_state,
            work,
            z,
            x,
            u,
            u_previous,
            log,
            stages,
            t0,
            Ts,
            substeps,
            n_samples,
            bound,
            tol,
            tail_start,
            reference,
            out[j],
            trajectories[j],
            (row(sensor_params, j), sensor_buffer, measured, row(actuator_params, j), actuator_state, applied),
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
    `reference` (a `SignalVector` of m signals), the metrics are of the angle errors
    |q_i - q_d,i| of the first m states (`fotsm.metrics.tracking`) instead of x.
    """

    def __init__(
        self,
        run: Experiment,
        tolerance: float = 1e-3,
        tail: float = 0.2,
        engine: str = "auto",
        divergence_bound: float = DEFAULT_DIVERGENCE_BOUND,
        reference: SignalVector | None = None,
    ) -> None:
        if run.T < run.Ts:
            raise ConfigurationError(f"T must be at least one sample period Ts = {run.Ts:g}; got T = {run.T:g}")
        self.prepared = PreparedRun(run.replace(T=run.Ts), engine, divergence_bound)  # checks, scratch arrays
        self.run = run
        self.loop = batch_loop if self.prepared.loop is closed_loop else interpreted(batch_loop)
        self.tolerance = float(tolerance)
        self.n_samples = run.n_samples()
        t_last = run.t0 + (self.n_samples - 1) * run.Ts
        self.tail_start = tail_start(run.t0, t_last, tail)
        self.u_previous = np.zeros(self.prepared.parts.n_inputs)
        if reference is None:
            self.reference = NO_REFERENCE
        elif reference.size > run.plant.n_states:
            raise ConfigurationError(
                f"a reference of {reference.size} signals needs as many states; the plant has {run.plant.n_states}"
            )
        else:
            self.reference = np.array(reference.packed())

    def execute(
        self,
        x0s: np.ndarray,
        plant_params: np.ndarray | None = None,
        law_params: np.ndarray | None = None,
        initial_states: np.ndarray | None = None,
        prepare_params: np.ndarray | None = None,
        sensor_params: np.ndarray | None = None,
        actuator_params: np.ndarray | None = None,
        trajectories: np.ndarray | None = None,
    ) -> np.ndarray:
        """Metrics (one row per row of x0s, columns `METRICS`); parameters default to the run's
        (the loop models' rows are `SensorModel.packed` and `ActuatorModel.packed`), and the
        trajectories' noise keys to 0, 1, 2, ..."""
        run, parts = self.run, self.prepared.parts
        starts = _rows("x0s", x0s, run.plant.n_states)
        plant = _rows("plant_params", run.plant.params if plant_params is None else plant_params, run.plant.params.size)
        law = _rows("law_params", parts.params if law_params is None else law_params, parts.params.size)
        states = _rows(
            "initial_states", parts.initial_state if initial_states is None else initial_states, parts.initial_state.size
        )
        prepared = _rows(
            "prepare_params", parts.prepare_params if prepare_params is None else prepare_params, parts.prepare_params.size
        )
        models = self.prepared.loop_models
        sensor = _rows(
            "sensor_params", models.sensor_params if sensor_params is None else sensor_params, models.sensor_params.size
        )
        actuator = _rows(
            "actuator_params", models.actuator_params if actuator_params is None else actuator_params, models.actuator_params.size
        )
        keys = (
            np.arange(starts.shape[0], dtype=np.int64)
            if trajectories is None
            else np.ascontiguousarray(trajectories, dtype=np.int64)
        )
        if keys.shape != (starts.shape[0],):
            raise ConfigurationError(
                f"trajectories must have one index per row of x0s ({starts.shape[0]}); got shape {keys.shape}"
            )
        longest = int(sensor[:, S_DELAY].max()) if np.any(sensor[:, S_ACTIVE]) else 0
        buffer = np.zeros(delay_line_size(longest, run.plant.n_states))
        out = np.empty((starts.shape[0], len(METRICS)))
        x, u, log, stages = self.prepared.scratch
        self.loop(
            run.plant.advance,
            plant,
            self.prepared.prepare,
            parts.prepare is not None,
            prepared,
            parts.law,
            law,
            states,
            starts,
            self.prepared.state,
            self.prepared.work,
            self.prepared.z,
            x,
            u,
            self.u_previous,
            log,
            stages,
            run.t0,
            run.Ts,
            run.substeps,
            self.n_samples,
            self.prepared.bound,
            self.tolerance,
            self.tail_start,
            self.reference,
            out,
            keys,
            sensor,
            buffer,
            models.measured,
            actuator,
            models.actuator_state,
            models.applied,
        )
        return out

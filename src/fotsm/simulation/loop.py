"""The sampled-data closed loop, defined once: measure, control, actuate, log, advance, check.

At each sample $t_k = t_0 + k T_s$ of a trajectory:

1. **measure**: the sensor's measurement $y_k$ of $x(t_k)$ (`loop_models.measure`; $x(t_k)$
   itself for the ideal sensor);
2. **control**: the controller's `prepare` and `law` on $y_k$ give $u_k$ and its logs, or a
   status that refuses the sample; while a delayed sensor has not delivered its first
   measurement the law does not run ($u_k = 0$, logs NaN);
3. **actuate**: the actuator turns $u_k$ into the input the plant receives
   (`loop_models.actuate`; $u_k$ itself for the ideal actuator);
4. **log**: the recorder notes the sample (the engine stores it, the batch kernel updates its
   online metrics);
5. **advance**: the plant over $[t_k, t_{k+1})$ with that input held, in `substeps` RK4 steps
   (its sample integrator, or one for a whole block of trajectories that share work);
6. **check**: the new state is finite and within the divergence bound.

A trajectory stops at a law's refusal (sample k) or at a failed check (sample k + 1): its
stop sample. `run_trajectories` runs the trajectories in blocks, side by side: every kernel reads row
r of the block's scratch and row j of each parameter matrix (a matrix of one row serves every
trajectory). `simulate` is a block of one row whose log stores every sample
(`engine.closed_loop`), the batch kernel blocks of 32 whose log tallies the metrics
(`batch.batch_loop`); python-control's
loop system runs steps 1-3 through `controller_sample` and the plant's own sample integrator,
and `export-c --verify` runs `simulate`'s loop with the C controller in the law slot.

The loop's arguments are tuples grouped by what they are (numba types them; the `*_TYPE`
constants are their types in the compiled entries' signatures):

- plant: `(params, x0s, bound, advance, shares, shared_advance)`: its parameter rows, the
  initial states, the divergence bound of the check, its sample integrator, and whether
  a block integrator moves the rows of a block together, and that integrator;
- controller: `(uses_prepare, prepare, prepare_params, law, law_params, initial_states)`;
- models: `(sensor_params, actuator_params, keys)`: the loop models' packed rows
  (`loop_models.SENSOR`, `ACTUATOR`) and each trajectory's noise key;
- clock: `(t0, Ts, substeps, n_samples)`;
- scratch (`Scratch`): a row per trajectory of a block, by owner: the plant's `(x, inputs,
  stages, table)`, the controller's `(law_state, work, z, u, log)`, the loop models'
  `(measured, sensor_buffer, applied, actuator_state)` and the block's `(running, stops)`;
- recorder: `(note, finish, outputs)`: the log's two kernels and what they write into
  (`fotsm.simulation.records`: the engine stores every sample, the batch kernel tallies
  the metrics): `note(outputs, clock, r, j, k, t, x, held, u, log, status)` after the control
  of sample k of trajectory j (block row r; x the state, held the plant's input, u and log the
  law's outputs), `finish(outputs, clock, r, j, status, end, x)` at the end of its block
  (`end` its last sample, the stop sample of one that stopped, x the state there).

Everything here is a kernel that allocates nothing: Python allocates the groups once
(`Scratch`, `PreparedRun`, `BatchRun`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numba import types

from fotsm.controllers.base import LawParts
from fotsm.kernels.jit import (
    ADVANCE_TYPE,
    F8,
    I8,
    LAW_TYPE,
    MATRIX,
    PREPARE_TYPE,
    SHARED_ADVANCE_TYPE,
    VECTOR,
    compiled,
    kernel,
)
from fotsm.kernels.rk4 import max_abs
from fotsm.kernels.status import DIVERGED, NONFINITE_STATE, OK
from fotsm.simulation.loop_models import A_ACTIVE, S_ACTIVE, actuate, actuator_state_size, measure
from fotsm.systems.base import no_shared_advance

#: The stop record of each row of a block (`Scratch`): its status and the sample it ended at
#: (integers held as floats, as every array of the loop is float64: generated C takes those).
STOP_STATUS, STOP_SAMPLE = 0, 1
PLANT_TYPE = types.Tuple((MATRIX, MATRIX, F8, ADVANCE_TYPE, types.boolean, SHARED_ADVANCE_TYPE))
CONTROLLER_TYPE = types.Tuple((types.boolean, PREPARE_TYPE, MATRIX, LAW_TYPE, MATRIX, MATRIX))
MODELS_TYPE = types.Tuple((MATRIX, MATRIX, VECTOR))
CLOCK_TYPE = types.Tuple((F8, F8, I8, I8))
SCRATCH_TYPE = types.Tuple(
    (
        types.Tuple((MATRIX, MATRIX, MATRIX, VECTOR)),
        types.UniTuple(MATRIX, 5),
        types.UniTuple(MATRIX, 4),
        types.Tuple((VECTOR, MATRIX)),
    )
)
#: One trajectory's controller and loop models at one sample, as `controller_side` takes them.
CONTROLLER_ROW_TYPE = types.Tuple((types.boolean, PREPARE_TYPE, VECTOR, LAW_TYPE, *(VECTOR,) * 6))
MODEL_ROW_TYPE = types.UniTuple(VECTOR, 3)


@kernel
def row(matrix, j):  # type: ignore[no-untyped-def]
    """Row j of `matrix`, or its only row."""
    return matrix[j] if matrix.shape[0] > 1 else matrix[0]


@kernel
def copy_into(target, source):  # type: ignore[no-untyped-def]
    """target = source, element by element (a slice assignment costs ~30 ns in numba)."""
    for i in range(source.size):
        target[i] = source[i]


@kernel
def copy_measurement(t, x, params, z):  # type: ignore[no-untyped-def]
    """z = x: the `prepare` slot of a law that reads the measured state as it is (the loop
    then passes x to the law directly and does not call it)."""
    copy_into(z, x)


@kernel
def control_sample(t, y, controller):  # type: ignore[no-untyped-def]
    """Control: the controller at one sample on the measurement y, its law's status.
    `controller` is (uses_prepare, prepare, prepare_params, law, law_params, law_state, work,
    z, u, log): prepare z (if the law uses it), then the law writes u and log."""
    uses_prepare, prepare, prepare_params, law, law_params, law_state, work, z, u, log = controller
    if uses_prepare:
        prepare(t, y, prepare_params, z)
        return law(t, z, law_params, law_state, work, u, log)
    return law(t, y, law_params, law_state, work, u, log)


@kernel
def controller_side(k, t, trajectory, x, controller, sensor, actuator):  # type: ignore[no-untyped-def]
    """Measure, control and actuate at sample k: the law's status and the input the plant
    receives (`applied`, or u itself for the ideal actuator). `sensor` is (params, delay line,
    measured), `actuator` (params, state, applied); `controller` as `control_sample` takes it.
    `trajectory` keys the sensor's noise."""
    sensor_params, line, measured = sensor
    actuator_params, actuator_state, applied = actuator
    u, log = controller[8], controller[9]
    ready = True
    y = x
    if sensor_params[S_ACTIVE] != 0.0:
        ready = measure(k, trajectory, x, sensor_params, line, measured)
        y = measured
    status = OK
    if ready:
        status = control_sample(t, y, controller)
    else:
        for i in range(u.size):
            u[i] = 0.0
        for i in range(log.size):
            log[i] = np.nan
    if actuator_params[A_ACTIVE] == 0.0:
        return status, u
    actuate(u, actuator_params, actuator_state, applied)
    return status, applied


@kernel
def state_status(x, bound):  # type: ignore[no-untyped-def]
    """Check: whether the state is finite and within the divergence bound (max |x_i| <= bound)."""
    peak = max_abs(x)
    if not np.isfinite(peak):
        return NONFINITE_STATE
    if peak > bound:
        return DIVERGED
    return OK


@kernel
def stop_row(r, status, k, block):  # type: ignore[no-untyped-def]
    """Row r of the block stopped at sample k with `status`: the others run on."""
    running, stops = block
    running[r] = 0.0
    stops[r, STOP_STATUS] = status
    stops[r, STOP_SAMPLE] = k


@kernel
def start_block(first, rows, x0s, initial_states, scratch, n_samples):  # type: ignore[no-untyped-def]
    """Rows 0..rows-1 of the block start trajectories first..first+rows-1 from their initial
    states, the actuator at rest; the other rows are idle."""
    x, law_state, actuator_state = scratch[0][0], scratch[1][0], scratch[2][3]
    running, stops = scratch[3]
    for r in range(x.shape[0]):
        running[r] = 1.0 if r < rows else 0.0
        stops[r, STOP_STATUS] = OK
        stops[r, STOP_SAMPLE] = n_samples - 1
        if r < rows:
            copy_into(x[r], x0s[first + r])
            copy_into(law_state[r], row(initial_states, first + r))
            for i in range(actuator_state.shape[1]):
                actuator_state[r, i] = 0.0


@kernel
def advance_block(t, rows, first, plant, clock, scratch):  # type: ignore[no-untyped-def]
    """Advance: every running row over [t, t + Ts] with its input held; by the plant's block
    integrator when it `shares` work between rows, else row by row."""
    params, advance, shares, shared_advance = plant[0], plant[3], plant[4], plant[5]
    Ts, substeps = clock[1], clock[2]
    x, inputs, stages, table = scratch[0]
    running = scratch[3][0]
    if shares:
        shared_advance(t, x, inputs, params, first, Ts, substeps, stages, table, running)
        return
    for r in range(rows):
        if running[r] != 0.0:
            advance(t, x[r], inputs[r], row(params, first + r), Ts, substeps, stages)


@kernel
def check_block(rows, k, bound, scratch):  # type: ignore[no-untyped-def]
    """Check every running row's state at sample k (`state_status`), stopping those that
    fail; how many run on."""
    x, block = scratch[0][0], scratch[3]
    running = block[0]
    alive = 0
    for r in range(rows):
        if running[r] != 0.0:
            status = state_status(x[r], bound)
            if status != OK:
                stop_row(r, status, k, block)
            else:
                alive += 1
    return alive


@kernel
def run_trajectories(plant, controller, models, clock, scratch, note, finish, outputs):  # type: ignore[no-untyped-def]
    """Every trajectory j of the plant's x0s, in blocks of as many rows as the scratch has:
    at each sample the controller's side of every running row (measure, control, actuate),
    its log, then the plant of every running row (advance) and its check. A row that stops
    (a law's refusal, a non-finite or diverging state) leaves the block; the others run on.
    Each row computes exactly what a trajectory run alone computes. The groups are described
    in the module's docstring."""
    x0s, bound = plant[1], plant[2]
    uses_prepare, prepare, prepare_params, law, law_params, initial_states = controller
    sensor_params, actuator_params, keys = models
    t0, Ts, n_samples = clock[0], clock[1], clock[3]
    x, inputs = scratch[0][0], scratch[0][1]
    law_state, work, z, u, log = scratch[1]
    measured, line, applied, actuator_state = scratch[2]
    block = scratch[3]
    running, stops = block
    width = x.shape[0]
    for first in range(0, x0s.shape[0], width):
        rows = min(width, x0s.shape[0] - first)
        start_block(first, rows, x0s, initial_states, scratch, n_samples)
        for k in range(n_samples):
            t = t0 + k * Ts
            for r in range(rows):
                if running[r] == 0.0:
                    continue
                j = first + r
                status, held = controller_side(
                    k,
                    t,
                    int(keys[j]),
                    x[r],
                    (
                        uses_prepare,
                        prepare,
                        row(prepare_params, j),
                        law,
                        row(law_params, j),
                        law_state[r],
                        work[r],
                        z[r],
                        u[r],
                        log[r],
                    ),
                    (row(sensor_params, j), line[r], measured[r]),
                    (row(actuator_params, j), actuator_state[r], applied[r]),
                )
                note(outputs, clock, r, j, k, t, x[r], held, u[r], log[r], status)
                if status == OK:
                    copy_into(inputs[r], held)
                else:
                    stop_row(r, status, k, block)
            if k + 1 == n_samples:
                break
            advance_block(t, rows, first, plant, clock, scratch)
            if check_block(rows, k + 1, bound, scratch) == 0:
                break
        for r in range(rows):
            finish(outputs, clock, r, first + r, int(stops[r, STOP_STATUS]), int(stops[r, STOP_SAMPLE]), x[r])


@compiled(I8(I8, F8, I8, VECTOR, CONTROLLER_ROW_TYPE, MODEL_ROW_TYPE, MODEL_ROW_TYPE))
def controller_sample(k, t, trajectory, x, controller, sensor, actuator):  # type: ignore[no-untyped-def]
    """`controller_side` from Python, for a simulator that keeps the loop's state itself
    (python-control's loop system): the law's status; the plant's input is `u` (in the
    controller tuple) or, with an actuator model, `applied`."""
    status, _ = controller_side(k, t, trajectory, x, controller, sensor, actuator)
    return status


def rows(matrix: np.ndarray) -> np.ndarray:
    """A vector or matrix as the loop's C-contiguous float64 matrix of rows."""
    return np.ascontiguousarray(np.atleast_2d(np.asarray(matrix, dtype=np.float64)))


def plant_group(
    advance: Callable[..., None], shared_advance: Callable[..., None] | None, params: np.ndarray, x0s: np.ndarray, bound: float
) -> tuple[Any, ...]:
    """The plant group: without a block integrator (None) the rows advance one by one."""
    shares = shared_advance is not None
    return (rows(params), rows(x0s), float(bound), advance, shares, shared_advance if shares else no_shared_advance())


def controller_group(
    parts: LawParts, law: Callable[..., int], params: np.ndarray, initial_states: np.ndarray, prepare_params: np.ndarray
) -> tuple[Any, ...]:
    """The controller group of `parts` with `law` (the law itself, its fast twin, or a stand-in
    for it) and these parameter rows."""
    prepare = copy_measurement if parts.prepare is None else parts.prepare
    return (parts.prepare is not None, prepare, rows(prepare_params), law, rows(params), rows(initial_states))


def models_group(sensor_params: np.ndarray, actuator_params: np.ndarray, keys: np.ndarray) -> tuple[Any, ...]:
    """The loop models' group of these packed rows (`SensorModel.packed`, `ActuatorModel.packed`)
    and each trajectory's noise key."""
    return (rows(sensor_params), rows(actuator_params), np.ascontiguousarray(keys, dtype=np.float64))


def clock_group(t0: float, Ts: float, substeps: int, n_samples: int) -> tuple[float, float, int, int]:
    """The clock group."""
    return (float(t0), float(Ts), int(substeps), int(n_samples))


class Scratch:
    """A row per trajectory of a block of `width`, allocated once: the plant's `x`, `inputs`
    (what it receives), RK4 `stages` and block integrator's `table` (`table_entries`); the
    controller's `law_state`, `work`, `z`, `u`, `log`; the loop models' `measured`, delay line
    (`line_entries`), `applied` and `actuator_state`; the block's `running` flags and `stops`."""

    def __init__(self, width: int, n_states: int, parts: LawParts, line_entries: int, table_entries: int = 0) -> None:
        m = parts.n_inputs
        self.x, self.inputs = np.empty((width, n_states)), np.zeros((width, m))
        self.stages, self.table = np.empty((5, n_states)), np.zeros(table_entries)
        self.law_state, self.work = np.empty((width, parts.initial_state.size)), np.zeros((width, parts.work_size))
        self.z, self.u, self.log = np.zeros((width, parts.z_size)), np.zeros((width, m)), np.zeros((width, len(parts.log_names)))
        self.measured, self.line = np.zeros((width, n_states)), np.zeros((width, line_entries))
        self.applied, self.actuator_state = np.zeros((width, m)), np.zeros((width, actuator_state_size(m)))
        self.running, self.stops = np.zeros(width), np.zeros((width, 2))
        self.group = (
            (self.x, self.inputs, self.stages, self.table),
            (self.law_state, self.work, self.z, self.u, self.log),
            (self.measured, self.line, self.applied, self.actuator_state),
            (self.running, self.stops),
        )

"""Many trajectories of one experiment in one compiled call, with their metrics computed online.

The batch loop runs the trajectories in blocks, side by side, each with the engine's own
per-sample kernels (`loop_control`, the plant's `advance`, `state_status`), so a trajectory of
the batch is the trajectory `simulate` gives, sample for sample; a plant whose rows can share
work (a disturbance of time alone) moves a whole block at once (`Plant.shared_advance`),
with the same floats. Nothing is stored per sample: as it goes, the loop keeps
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

from fotsm._validation import one_of, positive_int
from fotsm.errors import ConfigurationError
from fotsm.kernels.flavour import fast_twin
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
    interpreted,
    kernel,
)
from fotsm.kernels.rk4 import stage_table_size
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
    loop_control,
    state_status,
)
from fotsm.simulation.experiment import Experiment
from fotsm.simulation.generated_loop import BATCH, LOOPS, GeneratedLoops, compiler_available
from fotsm.simulation.loop_models import A_ACTIVE, S_ACTIVE, S_DELAY, delay_line_size
from fotsm.systems.base import no_shared_advance

#: The columns of `BatchRun.execute`'s result.
METRICS = ("status", "t_conv", "residual_band", "chattering", "max_abs_u", "t_end", "energy")
STATUS, T_CONV, BAND, CHATTERING, MAX_U, T_END, ENERGY = range(len(METRICS))
#: Trajectories run side by side in a block (`BatchRun`): enough to share a plant's
#: time-only work, few enough that a block's scratch stays in the first-level cache.
DEFAULT_BLOCK = 32


@kernel
def row(matrix, j):  # type: ignore[no-untyped-def]
    """Row j of `matrix`, or its only row."""
    return matrix[j] if matrix.shape[0] > 1 else matrix[0]


@kernel
def copy_into(target, source):  # type: ignore[no-untyped-def]
    """target = source, element by element."""
    for i in range(source.size):
        target[i] = source[i]


#: What the metrics keep of a trajectory while it runs (`fotsm.metrics.online`), a row per
#: trajectory of a block: the last sample outside the tolerance, the tail peak, the total
#: variation and the peak of u, the energy, the status, the sample it ended at.
TALLY = ("last_outside", "tail_peak", "variation", "peak_u", "energy", "status", "end")
LAST_OUTSIDE, TAIL_PEAK, VARIATION, PEAK_U, ENERGY_SUM, ROW_STATUS, END_SAMPLE = range(len(TALLY))


@kernel
def start_block(first, rows, x0s, initial_states, x, law_state, actuator_state, tally, running, n_samples):  # type: ignore[no-untyped-def]
    """Rows 0..rows-1 of the block start trajectories first..first+rows-1; the rest are idle."""
    for r in range(x.shape[0]):
        running[r] = 1.0 if r < rows else 0.0
        if r < rows:
            copy_into(x[r], x0s[first + r])
            copy_into(law_state[r], row(initial_states, first + r))
            for i in range(actuator_state.shape[1]):
                actuator_state[r, i] = 0.0
            for i in range(tally.shape[1]):
                tally[r, i] = 0.0
            tally[r, LAST_OUTSIDE] = -1.0
            tally[r, ROW_STATUS] = OK
            tally[r, END_SAMPLE] = n_samples - 1


@kernel
def end_row(r, status, k, tally, running):  # type: ignore[no-untyped-def]
    """Trajectory r of the block stopped at sample k with `status`: the others run on."""
    tally[r, ROW_STATUS] = status
    tally[r, END_SAMPLE] = k
    running[r] = 0.0


@kernel
def row_metrics(tally, t0, Ts, n_samples, out):  # type: ignore[no-untyped-def]
    """A trajectory's metrics (columns `METRICS`) from its tally: those of `fotsm.metrics` on
    the stored run, by the same per-sample updates. The convergence time is the last sample
    time with a magnitude >= tol (t0 if none; inf, "not reached", unless it then stays within
    tol over the dwell); a run stopped early (status != OK) has t_conv = band = inf."""
    status = int(tally[ROW_STATUS])
    t_end = t0 + int(tally[END_SAMPLE]) * Ts
    out[STATUS] = status
    if status != OK:
        out[T_CONV] = NOT_REACHED
        out[BAND] = np.inf
    else:
        settled = settled_sample(int(tally[LAST_OUTSIDE]), n_samples)
        out[T_CONV] = NOT_REACHED if settled == NOT_REACHED_SAMPLE else t0 + settled * Ts
        out[BAND] = tally[TAIL_PEAK]
    out[CHATTERING] = per_second(tally[VARIATION], t_end - t0)
    out[MAX_U] = tally[PEAK_U]
    out[T_END] = t_end
    out[ENERGY] = tally[ENERGY_SUM]


@kernel
def control_row(k, t, tol, tail_start, reference, trajectory, x, controller, u, tally, u_previous, inputs, loop_models):  # type: ignore[no-untyped-def]
    """Sample k of one row: note its magnitude (of max|x_i| or, with a reference, of the angle
    errors, `fotsm.metrics.tracking.error_magnitude`), run the controller's side of the loop
    (`loop_control`: `controller` as it takes it, u the law's output), copy the input the plant
    receives into `inputs` and note it; the law's status. `loop_models` is ((sensor params,
    delay line), measurement, (actuator params, actuator state), actuator output)."""
    sensor, measured, actuator, applied = loop_models
    magnitude = error_magnitude(t, x, reference)
    tally[LAST_OUTSIDE] = note_outside(int(tally[LAST_OUTSIDE]), k, magnitude, tol)
    tally[TAIL_PEAK] = note_tail_peak(tally[TAIL_PEAK], t, tail_start, magnitude)
    held = u if actuator[0][A_ACTIVE] == 0.0 else applied
    seen = x if sensor[0][S_ACTIVE] == 0.0 else measured
    status = loop_control(k, t, trajectory, x, seen, sensor, controller, u, actuator, held)
    if status == OK:
        copy_into(inputs, held)
        tally[VARIATION], tally[PEAK_U] = note_input(tally[VARIATION], tally[PEAK_U], k, inputs, u_previous)
    return status


@compiled(
    types.void(
        ADVANCE_TYPE,
        SHARED_ADVANCE_TYPE,
        types.boolean,
        MATRIX,
        PREPARE_TYPE,
        types.boolean,
        MATRIX,
        LAW_TYPE,
        *(MATRIX,) * 12,  # law_params, initial_states, x0s, then the block's scratch: law_state .. stages
        VECTOR,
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
        *(MATRIX,) * 7,  # sensor_params .. tally
        VECTOR,
    )
)
def batch_loop(  # type: ignore[no-untyped-def]
    advance,
    shared_advance,
    shares,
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
    inputs,
    log,
    stages,
    table,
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
    tally,
    running,
):
    """Every trajectory j of x0s, from x0s[j] with the law state initial_states[j]; its
    metrics into out[j] (columns `METRICS`).

    The trajectories run in blocks of x.shape[0], side by side: at each sample the controller
    of every running row, then the plant of every running row (`shared_advance` when the plant
    `shares` work between rows, else its `advance` row by row). A row that stops (a law's error,
    a non-finite or diverging state) leaves the block; the others run on. Each row computes
    exactly what a trajectory run alone computes. The scratch matrices have a row per
    trajectory of a block."""
    width = x.shape[0]
    for first in range(0, x0s.shape[0], width):
        rows = min(width, x0s.shape[0] - first)
        start_block(first, rows, x0s, initial_states, x, law_state, actuator_state, tally, running, n_samples)
        for k in range(n_samples):
            t = t0 + k * Ts
            for r in range(rows):
                if running[r] == 0.0:
                    continue
                j = first + r
                status = control_row(
                    k,
                    t,
                    tol,
                    tail_start,
                    reference,
                    trajectories[j],
                    x[r],
                    (uses_prepare, prepare, row(prepare_params, j), law, row(law_params, j), law_state[r], work[r], z[r], log[r]),
                    u[r],
                    tally[r],
                    u_previous[r],
                    inputs[r],
                    (
                        (row(sensor_params, j), sensor_buffer[r]),
                        measured[r],
                        (row(actuator_params, j), actuator_state[r]),
                        applied[r],
                    ),
                )
                if status != OK:
                    end_row(r, status, k, tally, running)
            if k + 1 == n_samples:
                break
            for r in range(rows):
                if running[r] != 0.0:
                    for i in range(inputs.shape[1]):
                        tally[r, ENERGY_SUM] += inputs[r, i] * inputs[r, i] * Ts
            if shares:
                shared_advance(t, x, inputs, plant_params, first, Ts, substeps, stages, table, running)
            else:
                for r in range(rows):
                    if running[r] != 0.0:
                        advance(t, x[r], inputs[r], row(plant_params, first + r), Ts, substeps, stages)
            alive = 0
            for r in range(rows):
                if running[r] != 0.0:
                    status = state_status(x[r], bound)
                    if status != OK:
                        end_row(r, status, k + 1, tally, running)
                    else:
                        alive += 1
            if alive == 0:
                break
        for r in range(rows):
            row_metrics(tally[r], t0, Ts, n_samples, out[first + r])


def _rows(name: str, values: np.ndarray, width: int) -> np.ndarray:
    matrix = np.ascontiguousarray(np.atleast_2d(np.asarray(values, dtype=np.float64)))
    if matrix.shape[1] != width or matrix.shape[0] == 0:
        raise ConfigurationError(f"{name} must have rows of {width} numbers; got shape {matrix.shape}")
    return matrix


class BatchRun:
    """Many trajectories of `run` (its plant, its controller's law, its horizon) that differ
    in x0, plant parameters and law parameters; `execute` gives their metrics.

    `tolerance` sets the convergence time (max|x_i| below it from then on) and `tail` the
    share of the horizon over which the residual band is taken (as `fotsm.metrics`). The
    trajectories run `block` at a time, side by side. With `exact=False` the law is its fast
    twin (`fotsm.kernels.flavour.fast_twin`: the same law with fewer transcendental calls),
    whose rows may differ from `simulate`'s in the last bits (docs/performance.md states the
    agreement measured); `exact=True` rows are `simulate`'s, bit for bit. `loop="c"` runs the
    batch kernel generated as C for this experiment (`fotsm.simulation.generated_loop`: the same
    rows, bit for bit, faster), `"auto"` does so where a C compiler is found and the loop can
    be generated, else runs numba's kernel (`loop_note` says which runs, in one line), `"numba"`
    (the default) runs numba's kernel. Given a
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
        block: int = DEFAULT_BLOCK,
        exact: bool = True,
        loop: str = "numba",
    ) -> None:
        if run.T < run.Ts:
            raise ConfigurationError(f"T must be at least one sample period Ts = {run.Ts:g}; got T = {run.T:g}")
        self.prepared = PreparedRun(run.replace(T=run.Ts), engine, divergence_bound)  # checks, scratch arrays
        self.run = run
        self.block = positive_int("block", block)
        compiled_loop = self.prepared.loop is closed_loop
        self.loop = batch_loop if compiled_loop else interpreted(batch_loop)
        shared = getattr(run.plant, "shared_advance", None) if compiled_loop else None
        self.shared_advance = no_shared_advance() if shared is None else shared
        if not isinstance(exact, bool):
            raise ConfigurationError(f"exact must be True or False; got {exact!r}")
        self.exact = exact
        self.law = self.prepared.parts.law if self.exact or not compiled_loop else fast_twin(self.prepared.parts.law)
        one_of("loop", loop, LOOPS)
        if loop == "c" and not compiled_loop:
            raise ConfigurationError("loop='c' needs a compiled plant and controller; a user function did not compile")
        if loop == "c" and not compiler_available():
            raise ConfigurationError("loop='c' needs a C compiler: install gcc or clang, or set CC")
        self.generated: GeneratedLoops | None = None
        if loop != "numba" and compiled_loop and compiler_available():
            self.generated = GeneratedLoops(batch_loop, BATCH, fallback=batch_loop if loop == "auto" else None)
            self.loop = self.generated
        self.tolerance = float(tolerance)
        self.n_samples = run.n_samples()
        t_last = run.t0 + (self.n_samples - 1) * run.Ts
        self.tail_start = tail_start(run.t0, t_last, tail)
        if reference is None:
            self.reference = NO_REFERENCE
        elif reference.size > run.plant.n_states:
            raise ConfigurationError(
                f"a reference of {reference.size} signals needs as many states; the plant has {run.plant.n_states}"
            )
        else:
            self.reference = np.array(reference.packed())

    @property
    def loop_note(self) -> str:
        """One line on where the batch loop runs (empty before the first batch of loop="auto")."""
        if self.generated is None:
            return "the batch loop runs on numba" + ("" if compiler_available() else " (no C compiler found)")
        if self.generated.note:
            return f"the batch loop {self.generated.note}"
        return "the batch loop runs as C generated for the experiment" if self.generated.loops else ""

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
        # the generated C is fixed for a width: every batch gets a whole block (idle rows are idle)
        width = self.block if self.generated is not None else min(self.block, starts.shape[0])
        n, m, n_logs = run.plant.n_states, parts.n_inputs, len(parts.log_names)
        out = np.empty((starts.shape[0], len(METRICS)))
        self.loop(
            run.plant.advance,
            self.shared_advance,
            self.shared_advance is not no_shared_advance(),
            plant,
            self.prepared.prepare,
            parts.prepare is not None,
            prepared,
            self.law,
            law,
            states,
            starts,
            np.empty((width, parts.initial_state.size)),
            np.zeros((width, parts.work_size)),
            np.zeros((width, parts.z_size)),
            np.empty((width, n)),
            np.zeros((width, m)),
            np.zeros((width, m)),
            np.zeros((width, m)),
            np.zeros((width, n_logs)),
            np.empty((5, n)),
            np.zeros(stage_table_size(plant.shape[1], run.substeps)),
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
            np.zeros((width, delay_line_size(longest, n))),
            np.zeros((width, n)),
            actuator,
            np.zeros((width, models.actuator_state.size)),
            np.zeros((width, m)),
            np.zeros((width, len(TALLY))),
            np.zeros(width),
        )
        return out

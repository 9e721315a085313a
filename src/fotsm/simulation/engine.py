"""The sampled-data closed loop, compiled: ZOH input, RK4 plant, the controller's law at Ts.

At each sample $t_k = t_0 + k T_s$ the loop runs the controller's `prepare` and `law` on
$x(t_k)$, holds $u_k$ over $[t_k, t_{k+1})$ and integrates the plant over the sample in
`substeps` RK4 steps. With a sensor or an actuator model (`loop_models`) the law reads the
sensor's measurement instead of $x(t_k)$ and the plant receives the actuator's output instead
of $u_k$; with both ideal the loop skips them and runs exactly as the ideal loop. It stops at the first non-finite or diverging state, or at a law's error
status, and returns (status, sample index); `simulate` turns those into errors.

The loop is compiled once, for the function types of `fotsm.kernels.jit`, whatever the plant and the
controller: they are passed in as compiled functions. When a user function cannot be compiled,
the loop runs as its interpreted twin (`fotsm.kernels.jit.interpreted`): the same code, in Python.
"""

from __future__ import annotations

import time

import numpy as np
from numba import types

from fotsm._validation import format_array, one_of, positive, positive_int
from fotsm.controllers.joint.tracking import tracking_reference
from fotsm.errors import ConfigurationError, DivergenceError, FotsmError, NonFiniteError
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
    is_compiled,
    kernel,
)
from fotsm.kernels.rk4 import max_abs
from fotsm.kernels.status import DIVERGED, NONFINITE_STATE, OK, Status
from fotsm.simulation.experiment import Experiment
from fotsm.simulation.generated_loop import ENGINE, LOOPS, GeneratedLoops, compiler_available
from fotsm.simulation.loop_models import (
    A_ACTIVE,
    ACTUATOR_STATE_BLOCKS,
    S_ACTIVE,
    actuate,
    measure,
)
from fotsm.simulation.memory import check_result_fits
from fotsm.simulation.result import SimulationResult

DEFAULT_DIVERGENCE_BOUND = 1e6
ENGINES = ("auto", "compiled", "python")


@kernel
def store_row(table, k, values, start=0):  # type: ignore[no-untyped-def]
    """table[k, start:start + values.size] = values, element by element (a slice assignment
    costs ~30 ns in numba)."""
    for i in range(values.size):
        table[k, start + i] = values[i]


@kernel
def copy_measurement(t, x, params, z):  # type: ignore[no-untyped-def]
    """z = x: the `prepare` slot of a law that reads the measured state as it is (the loop
    then passes x to the law directly and does not call it)."""
    for i in range(x.size):
        z[i] = x[i]


@kernel
def control_sample(t, x, z, uses_prepare, prepare, prepare_params, law, law_params, law_state, work, u, log):  # type: ignore[no-untyped-def]
    """The controller at one sample: prepare z (if the law uses it) and run the law; its status."""
    if uses_prepare:
        prepare(t, x, prepare_params, z)
        return law(t, z, law_params, law_state, work, u, log)
    return law(t, x, law_params, law_state, work, u, log)


@kernel
def state_status(x, bound):  # type: ignore[no-untyped-def]
    """Whether the state is finite and within the divergence bound (max |x_i| <= bound)."""
    peak = max_abs(x)
    if not np.isfinite(peak):
        return NONFINITE_STATE
    if peak > bound:
        return DIVERGED
    return OK


@kernel
def hold_and_advance(advance, t, x, u, plant_params, Ts, substeps, stages, bound):  # type: ignore[no-untyped-def]
    """The plant over one sample with u held; the status of the new state (`state_status`)."""
    advance(t, x, u, plant_params, Ts, substeps, stages)
    return state_status(x, bound)


@kernel
def loop_control(k, t, trajectory, x, measured, sensor, controller, u, actuator, applied):  # type: ignore[no-untyped-def]
    """The controller's side of sample k: measure (unless the sensor is ideal, when
    `measured` is x itself), run the law, and drive the actuator (unless it is ideal, when
    `applied` is u itself); the law's status. While a delayed sensor has not delivered its
    first measurement the law does not run: u = 0 and the logs are NaN. `sensor` is (params,
    delay line), `actuator` (params, state), `controller` (uses_prepare, prepare,
    prepare_params, law, law_params, law_state, work, z, log); u is the law's output."""
    sensor_params, sensor_buffer = sensor
    actuator_params, actuator_state = actuator
    uses_prepare, prepare, prepare_params, law, law_params, law_state, work, z, log = controller
    ready = True
    if sensor_params[S_ACTIVE] != 0.0:
        ready = measure(k, trajectory, x, sensor_params, sensor_buffer, measured)
    status = OK
    if ready:
        status = control_sample(t, measured, z, uses_prepare, prepare, prepare_params, law, law_params, law_state, work, u, log)
    else:
        for i in range(u.size):
            u[i] = 0.0
        for i in range(log.size):
            log[i] = np.nan
    if actuator_params[A_ACTIVE] != 0.0:
        actuate(u, actuator_params, actuator_state, applied)
    return status


@compiled(
    types.UniTuple(I8, 2)(
        ADVANCE_TYPE,
        VECTOR,
        PREPARE_TYPE,
        types.boolean,
        VECTOR,
        LAW_TYPE,
        *(VECTOR,) * 7,  # law_params, law_state, work, z, x, u, log
        MATRIX,
        F8,
        F8,
        I8,
        F8,
        VECTOR,
        *(MATRIX,) * 3,  # x_out, u_out, log_out
        *(VECTOR,) * 6,  # sensor_params .. applied
        I8,
    )
)
def closed_loop(  # type: ignore[no-untyped-def]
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
    log,
    stages,
    t0,
    Ts,
    substeps,
    bound,
    t_out,
    x_out,
    u_out,
    log_out,
    sensor_params,
    sensor_buffer,
    measured,
    actuator_params,
    actuator_state,
    applied,
    trajectory,
):
    """Run the loop from the state in `x` over `t_out.size` samples, writing t, x, the input
    the plant received and the logs (and, with an actuator model, the law's command in the
    columns of `log_out` after the logs); returns
    (status, k). The law reads x itself unless `uses_prepare`, then z as prepared. `u`, `log`,
    `stages` (5 x n), `measured` and `applied` are scratch; `trajectory` keys the noise."""
    n_samples = t_out.size
    ideal_sensor = sensor_params[S_ACTIVE] == 0.0
    ideal_actuator = actuator_params[A_ACTIVE] == 0.0
    seen = x if ideal_sensor else measured
    held = u if ideal_actuator else applied
    for i in range(actuator_state.size):
        actuator_state[i] = 0.0
    sensor, actuator = (sensor_params, sensor_buffer), (actuator_params, actuator_state)
    controller = (uses_prepare, prepare, prepare_params, law, law_params, law_state, work, z, log)
    for k in range(n_samples):
        t = t0 + k * Ts
        t_out[k] = t
        store_row(x_out, k, x)
        status = loop_control(k, t, trajectory, x, seen, sensor, controller, u, actuator, held)
        store_row(u_out, k, held)
        store_row(log_out, k, log)
        if not ideal_actuator:
            store_row(log_out, k, u, log.size)
        if status != OK:
            return status, k
        if k + 1 == n_samples:
            break
        status = hold_and_advance(advance, t, x, held, plant_params, Ts, substeps, stages, bound)
        if status != OK:
            t_out[k + 1] = t0 + (k + 1) * Ts
            store_row(x_out, k + 1, x)
            return status, k + 1
    return OK, n_samples


class PreparedRun:
    """One experiment with every array the loop needs, allocated once: `execute()` runs (or
    reruns, from the same initial state) the loop into them. `simulate` is one prepared run;
    benchmarks and batch studies rerun one without allocating."""

    def __init__(
        self, run: Experiment, engine: str = "auto", divergence_bound: float = DEFAULT_DIVERGENCE_BOUND, loop: str = "numba"
    ) -> None:
        one_of("engine", engine, ENGINES)
        one_of("loop", loop, LOOPS)
        self.bound = positive("divergence_bound", divergence_bound)
        if run.T < run.Ts:
            raise ConfigurationError(f"T must be at least one sample period Ts = {run.Ts:g}; got T = {run.T:g}")
        check_result_fits(run)  # before anything is allocated
        plant, parts = run.plant, run.controller.law_parts()
        prepare = copy_measurement if parts.prepare is None else parts.prepare
        fast = all(is_compiled(f) for f in (plant.advance, prepare, parts.law))
        if engine == "compiled" and not fast:
            raise ConfigurationError("engine='compiled' needs a compiled plant and controller; a user function did not compile")
        self.run, self.parts, self.prepare = run, parts, prepare
        self.loop = closed_loop if fast and engine != "python" else interpreted(closed_loop)
        if loop == "c" and not (self.loop is closed_loop and compiler_available()):
            raise ConfigurationError("loop='c' needs a compiled plant and controller and a C compiler (gcc or clang, or CC)")
        self.generated: GeneratedLoops | None = None
        if loop != "numba" and self.loop is closed_loop and compiler_available():
            self.generated = GeneratedLoops(closed_loop, ENGINE, fallback=closed_loop if loop == "auto" else None)
            self.loop = self.generated
        n, n_states, n_logs, m = run.n_samples(), plant.n_states, len(parts.log_names), parts.n_inputs
        self.t_out, self.x_out = np.empty(n), np.empty((n, n_states))
        commands = 0 if run.actuator.ideal else m  # the law's command, after the logs
        self.u_out, self.log_out = np.empty((n, m)), np.empty((n, n_logs + commands))
        self.state, self.work, self.z = np.empty_like(parts.initial_state), np.zeros(parts.work_size), np.zeros(parts.z_size)
        self.scratch = (np.empty(n_states), np.zeros(m), np.zeros(n_logs), np.empty((5, n_states)))
        self.loop_models = LoopArrays(run)

    def execute(self, trajectory: int = 0) -> tuple[int, int]:
        """Run the loop from the experiment's initial state; (status, last sample index).
        `trajectory` keys the sensor's noise (trajectory j of a batch draws the same noise)."""
        run, parts, models = self.run, self.parts, self.loop_models
        x, u, log, stages = self.scratch
        x[:] = run.x0
        self.state[:] = parts.initial_state
        status, k = self.loop(
            run.plant.advance,
            run.plant.params,
            self.prepare,
            parts.prepare is not None,
            parts.prepare_params,
            parts.law,
            parts.params,
            self.state,
            self.work,
            self.z,
            x,
            u,
            log,
            stages,
            run.t0,
            run.Ts,
            run.substeps,
            self.bound,
            self.t_out,
            self.x_out,
            self.u_out,
            self.log_out,
            models.sensor_params,
            models.sensor_buffer,
            models.measured,
            models.actuator_params,
            models.actuator_state,
            models.applied,
            int(trajectory),
        )
        return int(status), int(k)

    def result(self, wall_time: float = float("nan")) -> SimulationResult:
        """The arrays as a result (not copied)."""
        plant, log_names = self.run.plant, self.parts.log_names
        if not self.run.actuator.ideal:  # the law's command beside what the plant received
            log_names = (*log_names, *(f"{name}_command" for name in plant.input_names))
        return SimulationResult(
            t=self.t_out,
            x=self.x_out,
            inputs=self.u_out,
            logs=self.log_out,
            state_names=plant.state_names,
            input_names=plant.input_names,
            log_names=log_names,
            Ts=self.run.Ts,
            substeps=self.run.substeps,
            engine="compiled" if self.loop is closed_loop or self.generated is not None else "python",
            name=self.run.name,
            wall_time=wall_time,
            reference=tracking_reference(self.run.controller),
            input_limits=None if self.run.actuator.u_max is None else np.array(self.run.actuator.limits(plant.n_inputs)),
        )


class LoopArrays:
    """The loop models' packed parameters and scratch for one run: what `closed_loop` and the
    batch kernel read."""

    def __init__(self, run: Experiment) -> None:
        n, m = run.plant.n_states, run.plant.n_inputs
        self.sensor_params = run.sensor.packed(n)
        self.actuator_params = run.actuator.packed(m, run.Ts)
        self.sensor_buffer = np.zeros(run.sensor.buffer_size(n))
        self.measured = np.zeros(n)
        self.actuator_state = np.zeros(ACTUATOR_STATE_BLOCKS * m)
        self.applied = np.zeros(m)


def simulate(
    experiment: Experiment,
    *,
    Ts: float | None = None,
    T: float | None = None,
    substeps: int | None = None,
    divergence_bound: float = DEFAULT_DIVERGENCE_BOUND,
    engine: str = "auto",
    loop: str = "numba",
) -> SimulationResult:
    """Simulate `experiment`, optionally at another sample period `Ts`, horizon `T` or number
    of RK4 `substeps` per sample.

    `loop="c"` runs the engine's loop generated as C for the experiment
    (`fotsm.simulation.generated_loop`: the same result, bit for bit; compiled once, then kept
    on disk), `"auto"` does so where a C compiler is found and the loop can be generated.

    `engine="auto"` runs the compiled loop when the plant and the controller are compiled and
    the Python twin of the same loop otherwise; `"compiled"` refuses to fall back, `"python"`
    always interprets. A state that leaves `divergence_bound` (max |x_i|) stops the run with a
    `DivergenceError`; a NaN with a `NonFiniteError`; both carry the time, the state and the
    partial result (`error.result`).
    """
    if not isinstance(experiment, Experiment):
        raise ConfigurationError(f"simulate takes an Experiment; got {type(experiment).__name__}")
    run = experiment
    if Ts is not None:
        sample_period = positive("Ts", Ts)
        if sample_period != run.controller.Ts:  # ControllerLike has replace(), not with_sample_period()
            run = run.replace(controller=run.controller.replace(Ts=sample_period))
    if T is not None:
        run = run.replace(T=positive("T", T))
    if substeps is not None:
        run = run.replace(substeps=positive_int("substeps", substeps))
    prepared = PreparedRun(run, engine, divergence_bound, loop)
    run.plant.check(run.t0, run.x0)
    started = time.perf_counter()
    status, k = prepared.execute()
    result = prepared.result(time.perf_counter() - started)
    if status != Status.OK:
        z = prepared.z if prepared.parts.prepare is not None else result.x[k]
        raise _stopped(run, result, status, k, prepared.bound, z)
    return result


def _stopped(run: Experiment, result: SimulationResult, status: int, k: int, bound: float, z: np.ndarray) -> FotsmError:
    """The error for a run that stopped with `status` at sample k; it carries the partial result."""
    x_text = format_array(result.x[k])
    t = float(result.t[k])
    if status == Status.DIVERGED:
        error: FotsmError = DivergenceError(
            f"the state diverged: max|x_i| = {np.max(np.abs(result.x[k])):.3g} exceeds the divergence bound "
            f"{bound:g} at t = {t:.6g} s (x = {x_text}); the closed loop is unstable for these parameters",
            t=t,
            x=result.x[k].copy(),
        )
    elif status == Status.NONFINITE_STATE:
        last = k - 1
        culprit = ""
        try:  # the RK4 stages evaluate the plant at t, t + h/2 and t + h
            for time_in_sample in np.linspace(result.t[last], t, 2 * run.substeps + 1):
                run.plant.check(float(time_in_sample), result.x[last])
        except FotsmError as diagnosis:
            culprit = f": {diagnosis}"
        error = NonFiniteError(
            f"the plant state became non-finite between t = {result.t[last]:.6g} and {t:.6g} s "
            f"(last finite x = {format_array(result.x[last])}){culprit}",
            t=float(result.t[last]),
            x=result.x[last].copy(),
        )
    else:
        error = run.controller.explain(status, t, result.x[k], z)
    error.result = result.truncated(k + 1)  # type: ignore[attr-defined]
    return error

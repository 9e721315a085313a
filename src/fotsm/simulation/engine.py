"""The sampled-data closed loop of one experiment, compiled, into stored arrays: `simulate`.

The loop is `fotsm.simulation.loop` (measure, control, actuate, log, advance, check: ZOH input,
RK4 plant, the controller's law at Ts) run as a block of one trajectory, whose log stores t, x,
the input the plant received and the law's logs at every sample (`fotsm.simulation.records`).
It stops at the first non-finite or diverging state, or at a law's error status, and returns
(status, sample index); `simulate` turns those into errors that carry what the run reached,
its stop sample filled (`records.store_stop`).

The loop is compiled once, for the function types of `fotsm.kernels.jit`, whatever the plant and the
controller: they are passed in as compiled functions. When a user function cannot be compiled,
the loop runs as its interpreted twin (`fotsm.kernels.jit.interpreted`): the same code, in Python.
"""

from __future__ import annotations

import time

import numpy as np
from numba import types

from fotsm._validation import format_array, one_of, positive, positive_int
from fotsm.controllers.base import LawParts
from fotsm.controllers.joint.tracking import tracking_reference
from fotsm.errors import ConfigurationError, DivergenceError, FotsmError, NonFiniteError
from fotsm.kernels.jit import I8, compiled, interpreted, is_compiled
from fotsm.kernels.status import Status
from fotsm.simulation.experiment import Experiment
from fotsm.simulation.loop import (
    CLOCK_TYPE,
    CONTROLLER_TYPE,
    MODELS_TYPE,
    PLANT_TYPE,
    SCRATCH_TYPE,
    Scratch,
    clock_group,
    controller_group,
    models_group,
    plant_group,
    run_trajectories,
)
from fotsm.simulation.memory import check_result_fits
from fotsm.simulation.records import STORED_TYPE, store_sample, store_stop
from fotsm.simulation.result import SimulationResult

DEFAULT_DIVERGENCE_BOUND = 1e6
ENGINES = ("auto", "compiled", "python")


@compiled(types.UniTuple(I8, 2)(PLANT_TYPE, CONTROLLER_TYPE, MODELS_TYPE, CLOCK_TYPE, SCRATCH_TYPE, STORED_TYPE))
def closed_loop(plant, controller, models, clock, scratch, stored):  # type: ignore[no-untyped-def]
    """The loop (`fotsm.simulation.loop`, the groups of its docstring) for the one trajectory
    of the plant's x0s, its log storing t, x, the input the plant received and the logs at
    every sample into `stored` (`records.store_sample`, `records.store_stop`); (status, k), k
    its last sample (the stop sample of a run that stopped)."""
    run_trajectories(plant, controller, models, clock, scratch, store_sample, store_stop, stored)
    stops = scratch[3][1]
    return int(stops[0, 0]), int(stops[0, 1])


class PreparedRun:
    """One experiment with every array the loop needs, allocated once: `execute()` runs (or
    reruns, from the same initial state) the loop into them. `simulate` is one prepared run;
    benchmarks and batch studies rerun one without allocating. `parts` stands in for the
    controller's own law parts (`export.verify` runs the C controller so)."""

    def __init__(
        self,
        run: Experiment,
        engine: str = "auto",
        divergence_bound: float = DEFAULT_DIVERGENCE_BOUND,
        parts: LawParts | None = None,
    ) -> None:
        one_of("engine", engine, ENGINES)
        self.bound = positive("divergence_bound", divergence_bound)
        if run.T < run.Ts:
            raise ConfigurationError(f"T must be at least one sample period Ts = {run.Ts:g}; got T = {run.T:g}")
        check_result_fits(run)  # before anything is allocated
        plant = run.plant
        parts = run.controller.law_parts() if parts is None else parts
        self.run, self.parts = run, parts
        self.controller = controller_group(parts, parts.law, parts.params, parts.initial_state, parts.prepare_params)
        fast = all(is_compiled(f) for f in (plant.advance, self.controller[1], parts.law))
        if engine == "compiled" and not fast:
            raise ConfigurationError("engine='compiled' needs a compiled plant and controller; a user function did not compile")
        self.loop = closed_loop if fast and engine != "python" else interpreted(closed_loop)
        n, n_states, n_logs, m = run.n_samples(), plant.n_states, len(parts.log_names), parts.n_inputs
        self.t_out, self.x_out = np.empty(n), np.empty((n, n_states))
        commands = 0 if run.actuator.ideal else m  # the law's command, after the logs
        self.u_out, self.log_out = np.empty((n, m)), np.empty((n, n_logs + commands))
        self.scratch = Scratch(1, n_states, parts, run.sensor.buffer_size(n_states))
        self.plant = plant_group(plant.advance, None, plant.params, run.x0, self.bound)
        self.keys = np.zeros(1)
        self.models = models_group(run.sensor.packed(n_states), run.actuator.packed(m, run.Ts), self.keys)
        self.clock = clock_group(run.t0, run.Ts, run.substeps, n)
        self.outputs = (self.t_out, self.x_out, self.u_out, self.log_out)

    @property
    def compiled(self) -> bool:
        """Whether the loop runs compiled (else as its interpreted twin)."""
        return self.loop is closed_loop

    @property
    def z(self) -> np.ndarray:
        """The law's input at the last sample (when it has a `prepare`)."""
        return self.scratch.z[0]

    def execute(self, trajectory: int = 0) -> tuple[int, int]:
        """Run the loop from the experiment's initial state; (status, last sample index).
        `trajectory` keys the sensor's noise (trajectory j of a batch draws the same noise)."""
        self.keys[0] = positive_int("trajectory", trajectory, minimum=0)
        status, k = self.loop(self.plant, self.controller, self.models, self.clock, self.scratch.group, self.outputs)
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
            engine="compiled" if self.compiled else "python",
            name=self.run.name,
            wall_time=wall_time,
            reference=tracking_reference(self.run.controller),
            input_limits=None if self.run.actuator.u_max is None else np.array(self.run.actuator.limits(plant.n_inputs)),
        )


def simulate(
    experiment: Experiment,
    *,
    Ts: float | None = None,
    T: float | None = None,
    substeps: int | None = None,
    divergence_bound: float = DEFAULT_DIVERGENCE_BOUND,
    engine: str = "auto",
) -> SimulationResult:
    """Simulate `experiment`, optionally at another sample period `Ts`, horizon `T` or number
    of RK4 `substeps` per sample.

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
    prepared = PreparedRun(run, engine, divergence_bound)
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

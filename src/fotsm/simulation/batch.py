"""Many trajectories of one experiment in one compiled call, with their metrics computed online.

The batch loop is the engine's loop (`fotsm.simulation.loop`) in blocks of trajectories side by
side, with the same per-sample kernels, so a trajectory of the batch is the trajectory
`simulate` gives, sample for sample; a plant whose rows can share work (a disturbance of time
alone) moves a whole block at once (`Plant.shared_advance`), with the same floats. Nothing is
stored per sample: its log keeps what the metrics need (the last sample outside the
tolerance, the peak of max|x_i| in the tail, the total variation and the peak of u) by the
per-sample updates of `fotsm.metrics.online`, which the array functions of `fotsm.metrics` run
over a stored run: so memory does not grow with the horizon, a task can run thousands of
trajectories, and a row has the very floats `fotsm.metrics.summarize` gives for the same
trajectory (the stop sample of one that stopped included, as `simulate` fills it).

Per trajectory j the rows `x0s[j]`, `plant_params[j]`, `law_params[j]`, `initial_states[j]`,
`prepare_params[j]`, `sensor_params[j]` and `actuator_params[j]` are used; a matrix of one row
serves every trajectory. `trajectories[j]` keys trajectory j's sensor noise (its index in a
sweep), so that its noise does not depend on the batch it runs in. The metrics are those of the
true state and of the input the plant received (the actuator's output).
"""

from __future__ import annotations

import numpy as np
from numba import types

from fotsm._validation import format_array, matrix_rows, positive_int
from fotsm.errors import ConfigurationError
from fotsm.kernels.flavour import fast_twin
from fotsm.kernels.jit import compiled, interpreted
from fotsm.kernels.rk4 import stage_table_size
from fotsm.metrics.online import tail_start
from fotsm.metrics.tracking import NO_REFERENCE
from fotsm.signals import SignalVector
from fotsm.simulation import loop
from fotsm.simulation.engine import DEFAULT_DIVERGENCE_BOUND, PreparedRun
from fotsm.simulation.experiment import Experiment
from fotsm.simulation.loop import run_trajectories
from fotsm.simulation.loop_models import S_ACTIVE, S_DELAY, delay_line_size
from fotsm.simulation.records import BAND as BAND
from fotsm.simulation.records import CHATTERING as CHATTERING
from fotsm.simulation.records import ENERGY as ENERGY
from fotsm.simulation.records import LAST_OUTSIDE, TALLIED_TYPE, TALLY, tally_metrics, tally_sample
from fotsm.simulation.records import MAX_U as MAX_U
from fotsm.simulation.records import METRICS as METRICS
from fotsm.simulation.records import STATUS as STATUS
from fotsm.simulation.records import T_CONV as T_CONV
from fotsm.simulation.records import T_END as T_END

#: Trajectories run side by side in a block (`BatchRun`): enough to share a plant's
#: time-only work, few enough that a block's scratch stays in the first-level cache.
DEFAULT_BLOCK = 32


@compiled(types.void(loop.PLANT_TYPE, loop.CONTROLLER_TYPE, loop.MODELS_TYPE, loop.CLOCK_TYPE, loop.SCRATCH_TYPE, TALLIED_TYPE))
def batch_loop(plant, controller, models, clock, scratch, tallied):  # type: ignore[no-untyped-def]
    """Every trajectory j of the plant's x0s by the loop (`fotsm.simulation.loop`, the groups
    of its docstring), in blocks of the scratch's rows, its log tallying the metrics into
    tallied's metrics[j] (columns `METRICS`; `records.tally_sample`, `records.tally_metrics`)."""
    run_trajectories(plant, controller, models, clock, scratch, tally_sample, tally_metrics, tallied)


def _rows(name: str, values: np.ndarray, width: int, count: int | None = None) -> np.ndarray:
    """`values` as the kernel's matrix of rows of `width`: one row for every trajectory, or
    `count` rows, one per trajectory (the kernel reads row j, or the only row)."""
    matrix = matrix_rows(name, values, width)
    if count is not None and matrix.shape[0] not in (1, count):
        raise ConfigurationError(f"{name} must have one row, or one per row of x0s ({count}); got {matrix.shape[0]} rows")
    return matrix


def trajectory_keys(trajectories: object, count: int) -> np.ndarray:
    """The trajectories' noise keys: `count` integers in [0, 2**53) (the loop holds them as
    floats, exactly), or an error naming `trajectories`."""
    keys = np.asarray(trajectories)
    if keys.shape != (count,) or keys.dtype.kind not in "iu" or (count and not (0 <= keys.min() and keys.max() < 2**53)):
        raise ConfigurationError(
            f"trajectories must be {count} integer indices in [0, 2**53), one per row of x0s; got {format_array(keys)}"
        )
    return keys.astype(np.float64)


class BatchRun:
    """Many trajectories of `run` (its plant, its controller's law, its horizon) that differ
    in x0, plant parameters and law parameters; `execute` gives their metrics.

    `tolerance` sets the convergence time (max|x_i| below it from then on) and `tail` the
    share of the horizon over which the residual band is taken (as `fotsm.metrics`). The
    trajectories run `block` at a time, side by side. With `exact=False` the law is its fast
    twin (`fotsm.kernels.flavour.fast_twin`: the same law with fewer transcendental calls),
    whose rows may differ from `simulate`'s in the last bits (docs/performance.md states the
    agreement measured); `exact=True` rows are `simulate`'s, bit for bit. Given a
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
    ) -> None:
        if run.T < run.Ts:
            raise ConfigurationError(f"T must be at least one sample period Ts = {run.Ts:g}; got T = {run.T:g}")
        self.prepared = PreparedRun(run.replace(T=run.Ts), engine, divergence_bound)  # checks, scratch arrays
        self.run = run
        self.block = positive_int("block", block)
        compiled_loop = self.prepared.compiled
        self.loop = batch_loop if compiled_loop else interpreted(batch_loop)
        self.shared_advance = getattr(run.plant, "shared_advance", None) if compiled_loop else None
        if not isinstance(exact, bool):
            raise ConfigurationError(f"exact must be True or False; got {exact!r}")
        self.exact = exact
        self.law = self.prepared.parts.law if self.exact or not compiled_loop else fast_twin(self.prepared.parts.law)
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
        count = starts.shape[0]
        plant = _rows("plant_params", run.plant.params if plant_params is None else plant_params, run.plant.params.size, count)
        law = _rows("law_params", parts.params if law_params is None else law_params, parts.params.size, count)
        states = _rows(
            "initial_states",
            parts.initial_state if initial_states is None else initial_states,
            parts.initial_state.size,
            count,
        )
        prepared = _rows(
            "prepare_params",
            parts.prepare_params if prepare_params is None else prepare_params,
            parts.prepare_params.size,
            count,
        )
        own_sensor, own_actuator = self.prepared.models[0][0], self.prepared.models[1][0]
        sensor = _rows("sensor_params", own_sensor if sensor_params is None else sensor_params, own_sensor.size, count)
        actuator = _rows(
            "actuator_params", own_actuator if actuator_params is None else actuator_params, own_actuator.size, count
        )
        keys = np.arange(count, dtype=np.float64) if trajectories is None else trajectory_keys(trajectories, count)
        longest = int(sensor[:, S_DELAY].max()) if np.any(sensor[:, S_ACTIVE]) else 0
        width = min(self.block, starts.shape[0])
        n = run.plant.n_states
        out = np.empty((starts.shape[0], len(METRICS)))
        tally = np.zeros((starts.shape[0], len(TALLY)))
        tally[:, LAST_OUTSIDE] = -1.0
        scratch = loop.Scratch(width, n, parts, delay_line_size(longest, n), stage_table_size(plant.shape[1], run.substeps))
        u_previous = np.zeros((width, parts.n_inputs))
        self.loop(
            loop.plant_group(run.plant.advance, self.shared_advance, plant, starts, self.prepared.bound),
            loop.controller_group(parts, self.law, law, states, prepared),
            loop.models_group(sensor, actuator, keys),
            loop.clock_group(run.t0, run.Ts, run.substeps, self.n_samples),
            scratch.group,
            (tally, u_previous, self.reference, self.tolerance, self.tail_start, out),
        )
        return out

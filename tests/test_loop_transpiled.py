"""The closed loop's kernels (`fotsm.simulation.loop`) inside the transpiler's subset: the whole
loop, `run_trajectories` with the engine's recorder (every sample stored) and the batch's
(metrics tallied), transpiled to C with the groups as the compiled entries take them, compiled
and run; its outputs are `closed_loop`'s and `batch_loop`'s bit for bit in double precision,
with every loop model off and on. This is the entry a generated closed loop starts from. (The
manipulator's sample integrator is not in the subset: its rhs allocates; generated code
integrates its `rhs_kernel`, which takes its scratch from the caller.)"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import fotsm
from fotsm.kernels.rk4 import stage_table_size
from fotsm.simulation.batch import METRICS, BatchRun
from fotsm.simulation.engine import PreparedRun
from fotsm.simulation.loop import Scratch, run_trajectories
from fotsm.simulation.records import LAST_OUTSIDE, TALLY, store_sample, store_stop, tally_metrics, tally_sample
from fotsm.transpile import Argument, array, function, group, scalar
from fotsm.transpile.kinds import Kind
from transpiled import Compiled, same_bits

pytest.importorskip("cffi")

SAMPLES = 300


def shaped(value: Any) -> Argument:
    """The transpiler's argument for one value of a loop group: an array of its shape, a
    function bound at generation, a tuple, or a scalar of its kind."""
    if isinstance(value, tuple):
        return group(*(shaped(item) for item in value))
    if isinstance(value, np.ndarray):
        return array(value.shape)
    if callable(value):
        return function(value)
    if isinstance(value, bool | np.bool_):
        return scalar(Kind.BOOL)
    if isinstance(value, int):
        return scalar(Kind.INT)
    return scalar()


def real_loop(experiment: fotsm.Experiment) -> fotsm.Experiment:
    """The experiment with every loop model on: a noisy, quantized, delayed sensor and a
    delayed, quantized, rate-limited, saturating actuator with a lag."""
    n, m = experiment.plant.n_states, experiment.plant.n_inputs
    sensor = fotsm.SensorModel(noise_std=[1e-3] * n, resolution=[1e-3] * n, delay=2, seed=5)
    actuator = fotsm.ActuatorModel(
        u_max=[30.0] * m, rate_limit=[5e3] * m, resolution=[1e-2] * m, time_constant=[2e-3] * m, computation_delay=True
    )
    return experiment.replace(sensor=sensor, actuator=actuator)


def experiments() -> list[tuple[str, fotsm.Experiment]]:
    case2, case3 = (fotsm.paper_case(case).replace(T=SAMPLES * 1e-3) for case in (2, 3))
    return [("case2", case2), ("case2-real-loop", real_loop(case2)), ("case3-real-loop", real_loop(case3))]


@pytest.mark.parametrize(("name", "experiment"), experiments(), ids=[name for name, _ in experiments()])
def test_the_transpiled_loop_stores_the_engines_run_bit_for_bit(name: str, experiment: fotsm.Experiment) -> None:
    prepared = PreparedRun(experiment)
    groups = (prepared.plant, prepared.controller, prepared.models, prepared.clock, prepared.scratch.group)
    c = Compiled(run_trajectories, [*map(shaped, groups), function(store_sample), function(store_stop), shaped(prepared.outputs)])
    prepared.execute()
    expected = [np.copy(table) for table in prepared.outputs]
    for table in prepared.outputs:
        table.fill(np.nan)
    c(*groups, store_sample, store_stop, prepared.outputs)
    for table, reference in zip(prepared.outputs, expected, strict=True):
        assert same_bits(table, reference), name


def test_the_transpiled_loop_tallies_the_batchs_metrics_bit_for_bit() -> None:
    experiment = real_loop(fotsm.paper_case(2).replace(T=SAMPLES * 1e-3))
    batch = BatchRun(experiment, tolerance=1e-2, block=4)
    rows = 10
    x0s = np.random.default_rng(3).uniform(-3.0, 3.0, (rows, 2))
    x0s[7] = [1e4, 0.0]  # diverges: a stop inside a block
    expected = batch.execute(x0s)
    parts, run = batch.prepared.parts, batch.run
    plant = (*batch.prepared.plant[:1], x0s, *batch.prepared.plant[2:])
    controller = (*batch.prepared.controller[:3], batch.law, *batch.prepared.controller[4:])
    models = (*batch.prepared.models[:2], np.arange(rows, dtype=np.float64))
    scratch = Scratch(4, 2, parts, experiment.sensor.buffer_size(2), stage_table_size(run.plant.params.size, run.substeps))
    tally = np.zeros((rows, len(TALLY)))
    tally[:, LAST_OUTSIDE] = -1.0
    out = np.full((rows, len(METRICS)), np.nan)
    tallied = (tally, np.zeros((4, 1)), batch.reference, batch.tolerance, batch.tail_start, out)
    clock = (run.t0, run.Ts, run.substeps, batch.n_samples)
    groups = (plant, controller, models, clock, scratch.group)
    c = Compiled(run_trajectories, [*map(shaped, groups), function(tally_sample), function(tally_metrics), shaped(tallied)])
    c(*groups, tally_sample, tally_metrics, tallied)
    assert same_bits(out, expected)
    assert expected[7, 0] != 0  # the diverging row stopped

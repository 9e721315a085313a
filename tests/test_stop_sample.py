"""A run that stops early (divergence, a non-finite state, a law's refusal) leaves nothing
uninitialised in its result: the stop sample is filled (its time and state, the input held
into it, NaN logs), in the engine, and so in `fotsm run`'s files and in `export-c --verify`'s
loop (the same loop); the metrics of the stored run then equal the batch row of the same
trajectory, whose kernel tallies the samples up to the stop."""

from __future__ import annotations

import numpy as np
import pytest

import fotsm
from fotsm.errors import FotsmError
from fotsm.files.experiment_file import build_experiment, parse_config
from fotsm.kernels.status import Status
from fotsm.metrics import max_abs_control, max_jump, total_variation_rate
from fotsm.simulation.batch import CHATTERING, ENERGY, MAX_U, STATUS, T_END, BatchRun
from fotsm.simulation.engine import PreparedRun

#: A value no loop writes: its bit pattern in a result would be memory the loop left alone.
SENTINEL = 1.2345678e300
BOUND = 1e3
#: A model-based law whose plant's b becomes 0 at t = 0.1 s: the law refuses the sample.
SINGULAR = """
[system]
order = 2
f = "x2**3"
b = "max(0, 1 - 10*t)"
x0 = [1.0, 0.0]

[controller]
kind = "model-based"
alpha = "9/16"
beta = [10, 7]
k_eta = 40
gamma = 50

[simulation]
Ts = 1e-3
T = 2.0
"""


def experiment(status: Status) -> fotsm.Experiment:
    """A run that stops with `status`: the paper's model-free law on a plant it cannot hold
    (it leaves the bound), on a plant whose f is not defined for x1 < 0 (log: the state becomes
    NaN), or the model-based law of `SINGULAR`."""
    if status == Status.SINGULAR_INPUT_GAIN:
        return build_experiment(parse_config(SINGULAR))
    f, x0 = ("100*x2", [1.0, 1.0]) if status == Status.DIVERGED else ("log(x1)", [1.0, -3.0])
    case2 = fotsm.paper_case(2, Ts=1e-3)
    return case2.replace(plant=fotsm.ExpressionSystem(2, f=f, b=1.0), x0=np.array(x0), T=2.0)


STOPS = (Status.DIVERGED, Status.NONFINITE_STATE, Status.SINGULAR_INPUT_GAIN)


@pytest.mark.parametrize("status", STOPS, ids=[status.outcome for status in STOPS])
def test_the_stop_sample_is_filled_and_nothing_else_is_left_uninitialised(status: Status) -> None:
    prepared = PreparedRun(experiment(status), divergence_bound=BOUND)
    for table in prepared.outputs:
        table.fill(SENTINEL)
    stopped, k = prepared.execute()
    assert stopped == status and 0 < k < prepared.t_out.size - 1
    result = prepared.result().truncated(k + 1)
    for name in ("t", "x", "inputs", "logs"):
        assert not np.any(getattr(result, name) == SENTINEL), name
    assert result.t[k] == pytest.approx(k * 1e-3)
    np.testing.assert_array_equal(result.inputs[k], result.inputs[k - 1])  # the input held into it
    assert np.all(np.isnan(result.logs[k]))  # the law delivered nothing there
    if status == Status.DIVERGED:
        assert np.max(np.abs(result.x[k])) > BOUND


@pytest.mark.parametrize("status", STOPS, ids=[status.outcome for status in STOPS])
def test_the_stopped_runs_metrics_equal_the_batch_rows(status: Status) -> None:
    run = experiment(status)
    with pytest.raises(FotsmError) as stopped:
        fotsm.simulate(run, divergence_bound=BOUND)
    result = stopped.value.result  # type: ignore[attr-defined]
    row = BatchRun(run, divergence_bound=BOUND).execute(run.x0)[0]
    assert row[STATUS] == status and row[T_END] == result.t[-1]
    assert row[CHATTERING] == total_variation_rate(result.t, result.inputs)
    assert row[MAX_U] == max_abs_control(result.inputs)
    # the batch sums u^2 Ts sample by sample, the array function by numpy's pairwise sum of
    # u^2 dt: the same samples, so equal up to the order of the additions
    assert row[ENERGY] == pytest.approx(fotsm.metrics.control_energy(result.t, result.inputs), rel=1e-13)
    assert np.isfinite(max_jump(result.inputs))

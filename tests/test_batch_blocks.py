"""Trajectories run side by side in blocks: a row of a block is the trajectory run alone."""

import numpy as np
import pytest

import fotsm
from fotsm.errors import ConfigurationError
from fotsm.kernels.rk4 import stage_table_size
from fotsm.kernels.status import Status
from fotsm.simulation.batch import STATUS, T_END, BatchRun
from fotsm.systems.sinusoidal import SinusoidallyDisturbedChain

X0S = np.random.default_rng(3).uniform(-2.5, 2.5, (23, 2))  # some diverge at Ts = 1e-3


def real_loop(experiment: fotsm.Experiment) -> fotsm.Experiment:
    return experiment.replace(
        sensor=fotsm.SensorModel(noise_std=1e-4, resolution=1e-4, delay=2, seed=5),
        actuator=fotsm.ActuatorModel(u_max=30.0, rate_limit=1e5, time_constant=2e-3, computation_delay=True),
    )


@pytest.mark.parametrize("loop", ["ideal", "real"])
def test_the_block_size_changes_no_bit(loop: str) -> None:
    experiment = fotsm.paper_case(2, Ts=1e-3).replace(T=2.0)
    experiment = real_loop(experiment) if loop == "real" else experiment
    alone = BatchRun(experiment, block=1).execute(X0S)
    assert 0 < np.sum(alone[:, STATUS] != Status.OK) < len(X0S)  # the blocks hold stopped rows too
    for block in (4, 32):
        assert np.array_equal(BatchRun(experiment, block=block).execute(X0S), alone, equal_nan=True)


def test_a_stopped_row_leaves_its_block_and_the_others_run_on() -> None:
    experiment = fotsm.paper_case(2, Ts=1e-3).replace(T=2.0)
    rows = BatchRun(experiment).execute(X0S)
    stopped = rows[:, STATUS] != Status.OK
    assert np.all(rows[stopped, T_END] < 2.0) and np.all(rows[~stopped, T_END] == pytest.approx(2.0))
    for j in np.flatnonzero(~stopped)[:3]:  # a running row equals its trajectory in a batch of its own
        assert np.array_equal(BatchRun(experiment).execute(X0S[j]), rows[j : j + 1], equal_nan=True)


@pytest.mark.parametrize("substeps", [1, 3])
def test_the_shared_disturbance_moves_rows_as_the_plant_does(substeps: int) -> None:
    plant = SinusoidallyDisturbedChain(3, lambda t, x: 0.2 * x[1] ** 3, 1.5, amplitude=0.4, frequency=7.0)
    X = np.random.default_rng(0).normal(size=(5, 3))
    U = np.random.default_rng(1).normal(size=(5, 1))
    P = np.array([plant.params, [0.1, 20.0], [0.0, 1.0], [2.0, 3.0], [0.4, 7.0]])
    running = np.array([1.0, 1.0, 0.0, 1.0, 1.0])
    for params in (plant.params[None, :], P):
        moved, table = X.copy(), np.zeros(stage_table_size(2, substeps))
        plant.shared_advance(0.3, moved, U, params, 0, 0.01, substeps, np.empty((5, 3)), table, running)
        for r in range(5):
            expected = X[r].copy()
            if running[r]:
                own = params[0] if params.shape[0] == 1 else params[r]
                plant.advance(0.3, expected, U[r], own, 0.01, substeps, np.empty((5, 3)))
            assert np.array_equal(moved[r], expected)


def test_a_block_of_zero_trajectories_and_a_mode_not_a_bool_are_refused() -> None:
    experiment = fotsm.paper_case(2, Ts=1e-3).replace(T=0.1)
    with pytest.raises(ConfigurationError, match="block must be"):
        BatchRun(experiment, block=0)
    with pytest.raises(ConfigurationError, match="exact must be True or False; got 'no'"):
        BatchRun(experiment, exact="no")  # type: ignore[arg-type]

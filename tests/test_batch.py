"""The batch kernel: each trajectory and its online metrics are those of simulate + summarize."""

import numpy as np
import pytest

import fotsm
from fotsm.errors import ConfigurationError, DivergenceError
from fotsm.kernels.status import Status
from fotsm.simulation.batch import (
    BAND,
    CHATTERING,
    MAX_U,
    STATUS,
    T_CONV,
    T_END,
    BatchRun,
)
from helpers import same_row, stored_row


def reference_row(experiment: fotsm.Experiment, tol: float) -> list[float]:
    return stored_row(fotsm.simulate(experiment), tol)


def test_batch_rows_are_the_metrics_of_single_runs() -> None:
    experiment = fotsm.paper_case(2, Ts=1e-3).replace(T=3.0)
    x0s = np.array([[1.0, 0.0], [-1.5, 0.7], [0.3, -1.9], [1e-4, 0.0], [2.0, 2.0]])
    rows = BatchRun(experiment, tolerance=1e-3).execute(x0s)
    for x0, row in zip(x0s, rows, strict=True):
        assert same_row(row, reference_row(experiment.replace(x0=x0), 1e-3))


def test_a_diverging_trajectory_is_flagged_where_simulate_stops() -> None:
    experiment = fotsm.paper_case(2, Ts=1e-3).replace(T=3.0)
    rows = BatchRun(experiment).execute(np.array([[0.2, 2.2], [1.0, 0.0]]))
    with pytest.raises(DivergenceError) as stopped:
        fotsm.simulate(experiment.replace(x0=[0.2, 2.2]))
    assert rows[0, STATUS] == Status.DIVERGED and rows[0, T_END] == pytest.approx(stopped.value.t)
    assert rows[0, T_CONV] == np.inf and rows[0, BAND] == np.inf
    assert rows[1, STATUS] == Status.OK and rows[1, T_CONV] < 2.0  # the next trajectory starts afresh


def test_per_trajectory_law_parameters_of_a_model_based_controller() -> None:
    experiment = fotsm.paper_case(3, Ts=1e-3).replace(T=2.0)
    controllers = [experiment.controller.replace(k_eta=k) for k in (1.0, 3.0, 8.0)]
    parts = [c.law_parts() for c in controllers]
    rows = BatchRun(experiment, tolerance=1e-2).execute(
        np.tile(experiment.x0, (3, 1)),
        law_params=np.array([p.params for p in parts]),
        initial_states=np.array([p.initial_state for p in parts]),
    )
    for controller, row in zip(controllers, rows, strict=True):
        assert same_row(row, reference_row(experiment.replace(controller=controller), 1e-2))
    assert len({row[MAX_U] for row in rows}) == 3 and np.all(rows[:, CHATTERING] > 0)


def test_rows_of_the_wrong_size_are_refused() -> None:
    batch = BatchRun(fotsm.paper_case(2, Ts=1e-3).replace(T=0.1))
    with pytest.raises(ConfigurationError, match=r"x0s must have rows of 2 numbers; got shape \(1, 3\)"):
        batch.execute(np.zeros(3))
    with pytest.raises(ConfigurationError, match="law_params must have rows of"):
        batch.execute(np.zeros((2, 2)), law_params=np.zeros((2, 3)))

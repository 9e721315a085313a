"""The engine: agreement with a Python loop of step() calls, the Python twin, and its errors."""

import warnings

import numpy as np
import pytest

import fotsm
from fotsm.errors import (
    ConfigurationError,
    DivergenceError,
    NonFiniteError,
    PerformanceWarning,
)
from fotsm.metrics import convergence_time


def python_loop_of_steps(experiment: fotsm.Experiment, T: float) -> tuple[np.ndarray, np.ndarray]:
    """What a user would write: step() the controller, integrate the plant over each sample."""
    controller = experiment.controller
    controller.reset()
    plant, Ts = experiment.plant, controller.Ts
    n = experiment.n_samples(T)
    x = experiment.x0.copy()
    states, inputs = np.empty((n, plant.n_states)), np.empty(n)
    for k in range(n):
        t = k * Ts
        states[k] = x
        inputs[k] = controller.step(t, x)
        x = plant.integrate(t, x, inputs[k], Ts)
    return states, inputs


@pytest.mark.parametrize("case", [1, 2])
def test_compiled_engine_agrees_with_a_python_loop_of_steps(case: int) -> None:
    experiment = fotsm.paper_case(case)
    result = fotsm.simulate(experiment, T=1.0)
    states, inputs = python_loop_of_steps(experiment, 1.0)
    assert result.engine == "compiled"
    np.testing.assert_allclose(result.x, states, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(result.u, inputs, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("case", [1, 2, 3, 4])
def test_python_twin_of_the_engine_gives_the_same_convergence(case: int, paper_results: dict) -> None:
    compiled = paper_results[case]
    interpreted = fotsm.simulate(fotsm.paper_case(case), T=1.0, engine="python")
    assert interpreted.engine == "python"
    np.testing.assert_allclose(interpreted.x, compiled.x[: interpreted.t.size], rtol=1e-12, atol=1e-14)


def test_a_python_only_function_runs_on_the_python_engine_with_a_warning() -> None:
    class Gain:
        value = 1.0

    with pytest.warns(PerformanceWarning, match=r"f\(t, x\) could not be compiled by numba \(Untyped global name"):
        plant = fotsm.ChainSystem(2, f=lambda t, x: Gain.value * float(x[1]) * 0.0)
    reference = fotsm.ChainSystem(2, f=0.0)
    controller = fotsm.paper_case(2).controller.with_sample_period(1e-3)
    slow = fotsm.simulate(fotsm.Experiment(plant, controller, [1.0, 0.0], T=3.0))
    fast = fotsm.simulate(fotsm.Experiment(reference, controller, [1.0, 0.0], T=3.0))
    assert slow.engine == "python" and fast.engine == "compiled"
    np.testing.assert_allclose(slow.x, fast.x, rtol=1e-12, atol=1e-14)


def test_engine_compiled_refuses_a_python_function() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PerformanceWarning)
        plant = fotsm.ChainSystem(2, f=lambda t, x: float(np.asarray(x).tolist()[1]))
    experiment = fotsm.Experiment(plant, fotsm.paper_case(2).controller, [1.0, 0.0], T=1.0)
    with pytest.raises(ConfigurationError, match="engine='compiled'"):
        fotsm.simulate(experiment, engine="compiled")


def test_substeps_refine_the_same_loop() -> None:
    coarse = fotsm.simulate(fotsm.paper_case(1), Ts=1e-3, T=3.0)
    fine = fotsm.simulate(fotsm.paper_case(1), Ts=1e-3, T=3.0, substeps=4)
    assert fine.substeps == 4 and fine.t.size == coarse.t.size == 3001
    assert np.max(np.abs(fine.x - coarse.x)) < 1e-6


def test_samples_are_exact_multiples_of_ts() -> None:
    result = fotsm.simulate(fotsm.paper_case(2), Ts=0.1, T=0.3)
    np.testing.assert_array_equal(result.t, [0.0, 0.1, 0.2, 0.30000000000000004])


def test_a_user_function_returning_nan_is_named() -> None:
    plant = fotsm.ChainSystem(2, f=lambda t, x: np.sqrt(1.0 - t))
    experiment = fotsm.Experiment(plant, fotsm.paper_case(2).controller.with_sample_period(1e-3), [1.0, 0.0], T=2.0)
    with pytest.raises(
        NonFiniteError, match=r"non-finite between t = 1 and 1.001 s.*f\(t, x\) returned nan at t = 1.0005"
    ) as error:
        fotsm.simulate(experiment)
    assert error.value.t == pytest.approx(1.0)
    assert error.value.result.t[-1] == pytest.approx(1.001)


def test_a_function_failing_at_the_start_is_named() -> None:
    plant = fotsm.ChainSystem(2, d=lambda t, x: 1.0 / x[0])
    experiment = fotsm.Experiment(plant, fotsm.paper_case(2).controller, [0.0, 0.0], T=1.0)
    with pytest.raises(ConfigurationError, match=r"d\(t, x\) returned inf at t = 0, x = \[0., 0.\]"):
        fotsm.simulate(experiment)


def test_a_diverging_run_stops_with_its_time_and_state() -> None:
    plant = fotsm.ChainSystem(2, f=lambda t, x: x[1] ** 3)
    controller = fotsm.ModelFreeController(fotsm.FOTSMManifold([10, 7], 0.9), k_eta=0.01, gamma=50, chi=5, Ts=1e-3)
    with pytest.raises(DivergenceError, match=r"divergence bound 1000 at t = [0-9.]+ s \(x = \[") as error:
        fotsm.simulate(fotsm.Experiment(plant, controller, [1.0, 0.5], T=10.0), divergence_bound=1e3)
    assert np.max(np.abs(error.value.x)) > 1e3
    assert 0 < error.value.t < 10


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"x0": [1.0, np.inf]}, "x0 must be finite"),
        ({"x0": [1.0, 0.0, 0.0]}, "x0 must have 2 entries"),
        ({"x0": [[1.0, 0.0]]}, "x0 must be 2 numbers"),
        ({"T": 0.0}, "T must be > 0"),
        ({"T": -1.0}, "T must be > 0"),
        ({"substeps": 0}, "substeps must be an integer >= 1"),
    ],
)
def test_bad_experiments_are_refused(fields: dict, message: str) -> None:
    with pytest.raises(ConfigurationError, match=message):
        fotsm.paper_case(1).replace(**fields)


def test_bad_simulate_arguments_are_refused() -> None:
    experiment = fotsm.paper_case(1)
    with pytest.raises(ConfigurationError, match="Ts must be > 0"):
        fotsm.simulate(experiment, Ts=-1e-3)
    with pytest.raises(ConfigurationError, match="T must be at least one sample period"):
        fotsm.simulate(experiment, T=1e-5)
    with pytest.raises(ConfigurationError, match="engine must be one of"):
        fotsm.simulate(experiment, engine="gpu")
    with pytest.raises(ConfigurationError, match="simulate takes an Experiment"):
        fotsm.simulate(experiment.plant)  # type: ignore[arg-type]


def test_a_controller_for_another_order_is_refused() -> None:
    with pytest.raises(ConfigurationError, match="measures 3 states but the plant has 2"):
        fotsm.Experiment(fotsm.paper_second_order(), fotsm.paper_case(3).controller, [1.0, 0.0], 1.0)


def test_convergence_time_of_python_twin_matches_over_the_full_run(paper_results: dict) -> None:
    twin = fotsm.simulate(fotsm.paper_case(1), engine="python", T=3.0)
    compiled = paper_results[1]
    assert convergence_time(twin.t, twin.x, 1e-3) == pytest.approx(convergence_time(compiled.t, compiled.x, 1e-3), abs=1e-3)

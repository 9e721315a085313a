"""Every public entry to a compiled kernel checks its input's shape, dtype and type first:
compiled code reads and writes exactly the sizes it was given (no bounds checks), so a vector
too long or too short would be read or written out of bounds (a crash, or wrong values with
no error). Each entry gets wrong sizes, 2-D input, wrong types and non-numbers, and refuses
each with a `FotsmError` naming the argument and what it allows; the right input still runs."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import fotsm
from fotsm.errors import FotsmError
from fotsm.interop.control import sampled_loop_system
from fotsm.metrics import (
    control_energy,
    convergence_time,
    high_frequency_share,
    max_abs_control,
    max_jump,
    reaching_time,
    residual_band,
    total_variation_rate,
)
from fotsm.simulation.batch import BatchRun
from fotsm.simulation.engine import PreparedRun

N = 2  # the states of the paper's Case 2 plant (one input)


def wrong_vectors(size: int) -> list[tuple[str, Any]]:
    """(what is wrong, value) for an entry that takes `size` numbers."""
    return [
        ("too long", np.ones(size + 3)),
        ("too short", np.ones(max(size - 1, 0)) if size > 1 else np.ones(0)),
        ("2-D", np.ones((size, 2))),
        ("strings", ["a"] * size),
        ("numeric strings", ["1.0"] * size),
        ("complex", np.ones(size, dtype=complex)),
        ("booleans", np.ones(size, dtype=bool)),
        ("None", None),
        ("ragged", [[1.0], [1.0, 2.0]]),
    ]


def case2() -> fotsm.Experiment:
    return fotsm.paper_case(2).replace(T=0.05)


def entries() -> list[tuple[str, Callable[[Any], Any], str, int]]:
    """(entry, call with the value in the checked slot, the argument's name, its size)."""
    run = case2()
    plant, controller = run.plant, run.controller
    sensor = fotsm.Sensor(fotsm.SensorModel(noise_std=1e-3, delay=1), N)
    actuator = fotsm.Actuator(fotsm.ActuatorModel(u_max=5.0, rate_limit=100.0), 1, run.Ts)
    return [
        ("Sensor.measure", sensor.measure, "x", N),
        ("Actuator.apply", actuator.apply, "u", 1),
        ("step", lambda x: controller.step(0.0, x), "x", N),
        ("evaluate", lambda x: controller.evaluate(0.0, x, controller.state), "x", N),
        ("Plant.integrate x", lambda x: plant.integrate(0.0, x, 0.0, run.Ts), "x", N),
        ("Plant.integrate u", lambda u: plant.integrate(0.0, run.x0, u, run.Ts), "u", 1),
        ("Plant.dynamics", lambda x: plant.dynamics(0.0, x, 0.0), "x", N),
    ]


@pytest.mark.parametrize(("entry", "call", "name", "size"), entries(), ids=[entry[0] for entry in entries()])
def test_a_wrong_vector_is_refused_naming_the_argument(entry: str, call: Callable[[Any], Any], name: str, size: int) -> None:
    call(np.zeros(size) + 0.1)  # the right input runs
    for what, value in wrong_vectors(size):
        with pytest.raises(FotsmError, match=rf"^{name} must "):
            call(value)
        del what


def test_the_time_of_a_step_must_be_a_real_number() -> None:
    controller = case2().controller
    for t in ("ab", None, [0.0], complex(1, 1), float("nan")):
        with pytest.raises(FotsmError, match=r"^t must be"):
            controller.step(t, np.zeros(N))  # type: ignore[arg-type]


def test_sensor_and_actuator_refuse_bad_construction() -> None:
    for make, message in (
        (lambda: fotsm.Sensor(fotsm.SensorModel(), -1), "n_states must be an integer >= 1"),
        (lambda: fotsm.Sensor(fotsm.SensorModel(), 0), "n_states must be an integer >= 1"),
        (lambda: fotsm.Sensor(None, 2), "model must be a fotsm.SensorModel"),  # type: ignore[arg-type]
        (lambda: fotsm.Sensor(fotsm.SensorModel(), 2, trajectory=-1), "trajectory must be an integer >= 0"),
        (lambda: fotsm.Actuator(fotsm.ActuatorModel(), 0, 1e-3), "n_inputs must be an integer >= 1"),
        (lambda: fotsm.Actuator(None, 1, 1e-3), "model must be a fotsm.ActuatorModel"),  # type: ignore[arg-type]
    ):
        with pytest.raises(FotsmError, match=message):
            make()


METRICS_OF_T_AND_SIGNAL = [
    ("convergence_time", lambda t, x: convergence_time(t, x, 1e-2), "x"),
    ("reaching_time", lambda t, s: reaching_time(t, s, 1e-2), "s"),
    ("residual_band", residual_band, "x"),
    ("total_variation_rate", total_variation_rate, "u"),
    ("control_energy", control_energy, "u"),
]


@pytest.mark.parametrize(("metric", "call", "name"), METRICS_OF_T_AND_SIGNAL, ids=[m[0] for m in METRICS_OF_T_AND_SIGNAL])
def test_metrics_refuse_signals_that_do_not_fit_their_times(metric: str, call: Callable[..., float], name: str) -> None:
    t = np.arange(10) * 1e-3
    call(t, np.ones((10, 2)))  # the right input runs
    for value in (np.ones(11), np.ones((9, 2)), np.ones((10, 2, 2)), ["a"] * 10, np.ones((10, 0)), None):
        with pytest.raises(FotsmError, match=rf"^{name} must "):
            call(t, value)
    for times in (np.arange(12) * 1e-3, "ab", np.zeros((10, 2)), np.array([])):
        with pytest.raises(FotsmError, match=r"^(t|x|s|u) must "):
            call(times, np.ones((10, 2)))


@pytest.mark.parametrize("metric", [max_abs_control, max_jump, lambda u: high_frequency_share(u, 1e-3)])
def test_metrics_of_a_signal_refuse_non_numbers_and_empty_input(metric: Callable[[Any], float]) -> None:
    metric(np.ones((10, 2)))
    for value in (np.ones(0), np.ones((10, 2, 2)), ["a"] * 3, None):
        with pytest.raises(FotsmError, match=r"^u must "):
            metric(value)


def test_a_batch_refuses_rows_that_do_not_fit() -> None:
    batch = BatchRun(case2())
    x0s = np.zeros((5, N)) + 0.5
    batch.execute(x0s)
    bad: list[tuple[dict[str, Any], str]] = [
        ({"x0s": np.zeros((5, N + 1))}, "x0s must have rows of 2 numbers"),
        ({"x0s": np.zeros((0, N))}, "x0s must have rows of 2 numbers"),
        ({"x0s": [["a", "b"]]}, "x0s must be rows of 2 numbers of real numbers"),
        (
            {"plant_params": np.zeros((3, batch.run.plant.params.size))},
            r"plant_params must have one row, or one per row of x0s \(5\)",
        ),
        ({"law_params": np.zeros((2, batch.prepared.parts.params.size))}, "law_params must have one row, or one per row"),
        ({"initial_states": np.zeros((1, batch.prepared.parts.initial_state.size + 1))}, "initial_states must have rows of"),
        ({"trajectories": np.arange(4)}, "trajectories must be 5 integer indices"),
        ({"trajectories": np.arange(5) + 0.5}, "trajectories must be 5 integer indices"),
        ({"trajectories": -np.arange(5)}, "trajectories must be 5 integer indices"),
    ]
    for changes, message in bad:
        arguments = {"x0s": x0s, **changes}
        with pytest.raises(FotsmError, match=message):
            batch.execute(**arguments)


def test_a_prepared_run_refuses_a_trajectory_that_is_not_an_index() -> None:
    prepared = PreparedRun(case2())
    for trajectory in (-1, 0.5, "ab", None):
        with pytest.raises(FotsmError, match="trajectory must be an integer >= 0"):
            prepared.execute(trajectory)  # type: ignore[arg-type]


def test_the_python_control_loop_refuses_a_state_or_input_of_another_size() -> None:
    run = case2()
    system = sampled_loop_system(run.plant, run.controller, sensor=fotsm.SensorModel(delay=1))
    state, inputs = np.zeros(system.nstates), np.zeros(system.ninputs)
    system.updfcn(0.0, state, inputs, {})  # the right sizes run
    for name, call in (
        ("state", lambda value: system.updfcn(0.0, value, inputs, {})),
        ("input", lambda value: system.updfcn(0.0, state, value, {})),
        ("state", lambda value: system.outfcn(0.0, value, inputs, {})),
    ):
        for value in (np.zeros(system.nstates + 2), np.zeros(1), ["a"] * 3):
            with pytest.raises(FotsmError, match=rf"^{name} must "):
                call(value)

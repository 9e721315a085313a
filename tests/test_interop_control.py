"""python-control systems of fotsm's plants, controllers and sampled loop, against the engine."""

import control
import numpy as np
import pytest

import fotsm
from fotsm.controllers.base import LawParts, SampledController
from fotsm.errors import ConfigurationError
from fotsm.interop.control import controller_system, plant_system, sampled_loop_system
from fotsm.kernels.jit import kernel


@pytest.mark.parametrize("case", [1, 2])
def test_python_control_runs_the_sampled_loop_as_the_engine_does(case: int) -> None:
    experiment = fotsm.paper_case(case)  # the paper's Ts = 1e-4: 10,001 samples over 1 s
    engine = fotsm.simulate(experiment, T=1.0)
    loop = sampled_loop_system(experiment.plant, experiment.controller)
    response = control.input_output_response(loop, engine.t, 0.0, [experiment.x0, experiment.controller.state])
    assert loop.isdtime() and loop.dt == experiment.Ts
    np.testing.assert_array_equal(response.time, engine.t)
    outputs = dict(zip(loop.output_labels, response.outputs, strict=True))
    np.testing.assert_allclose(np.stack([outputs["x1"], outputs["x2"]], axis=1), engine.x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(outputs["u"], engine.u, rtol=0, atol=1e-9)
    np.testing.assert_allclose(outputs["s"], engine.s, rtol=0, atol=1e-9)


def test_interconnect_joins_the_sampled_plant_and_the_controller_by_name() -> None:
    experiment = fotsm.paper_case(2, Ts=1e-3)
    engine = fotsm.simulate(experiment, T=1.0)
    plant = plant_system(experiment.plant, experiment.Ts)
    controller = controller_system(experiment.controller, experiment.plant)
    loop = control.interconnect([plant, controller], inputs=[], outputs=["x1", "x2", "u"])
    assert loop.dt == 1e-3 and loop.nstates == 2 + experiment.controller.state.size
    response = control.input_output_response(loop, engine.t, 0.0, [experiment.x0, experiment.controller.state])
    np.testing.assert_allclose(response.outputs[:2].T, engine.x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(response.outputs[2], engine.u, rtol=0, atol=1e-9)


def test_the_continuous_plant_is_the_plants_right_hand_side() -> None:
    plant = fotsm.paper_second_order()
    system = plant_system(plant)
    assert system.isctime() and system.state_labels == ["x1", "x2"] and system.input_labels == ["u"]
    np.testing.assert_array_equal(system.dynamics(0.3, [0.5, -0.2], [1.5]), plant.dynamics(0.3, [0.5, -0.2], 1.5))
    times = np.linspace(0.0, 1.0, 11)
    response = control.input_output_response(system, times, 0.5, [1.0, 0.0], solve_ivp_kwargs={"rtol": 1e-11, "atol": 1e-12})
    x = np.array([1.0, 0.0])
    for k in range(100):
        x = plant.integrate(k * 0.01, x, 0.5, 0.01, substeps=4)
    np.testing.assert_allclose(response.states[:, -1], x, rtol=1e-8)


def test_controller_functions_are_pure() -> None:
    controller = fotsm.paper_case(1, Ts=1e-3).controller
    controller.step(0.0, [1.0, 0.0])
    before = controller.state
    system = controller_system(controller)
    state, x = controller.state, np.array([0.9, -0.3])
    first = system.output(1e-3, state, x), system.dynamics(1e-3, state, x)
    second = system.output(1e-3, state, x), system.dynamics(1e-3, state, x)
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
    np.testing.assert_array_equal(state, before)
    np.testing.assert_array_equal(controller.state, before)
    assert first[0][0] == controller.step(1e-3, x)  # the same sample as step() gives
    np.testing.assert_array_equal(controller.state, first[1])


def test_the_loops_inputs_add_an_input_disturbance_and_measurement_noise() -> None:
    experiment = fotsm.paper_case(2, Ts=1e-3)
    controller, plant = experiment.controller, experiment.plant
    loop = sampled_loop_system(plant, controller)
    assert loop.input_labels == ["d_u", "n_x1", "n_x2"]
    times = np.arange(500) * 1e-3
    noise = 1e-3 * np.sin(np.arange(500.0))
    response = control.input_output_response(
        loop, times, [np.full(500, 0.5), noise, np.zeros(500)], [experiment.x0, controller.state]
    )
    controller.reset()
    x = experiment.x0.copy()
    for k, t in enumerate(times):
        np.testing.assert_allclose(response.states[:2, k], x, rtol=0, atol=1e-12)
        u = controller.step(t, x + np.array([noise[k], 0.0]))  # measurement noise on x1
        x = plant.integrate(t, x, u + 0.5, 1e-3)


@kernel
def two_input_rhs(t, x, u, params, dx):  # type: ignore[no-untyped-def]
    """A coupled two-input plant: p' = v + u1, v' = -p + 0.1 sin(20 t) + u2."""
    dx[0] = x[1] + u[0]
    dx[1] = -x[0] + 0.1 * np.sin(20.0 * t) + u[1]


@kernel
def integral_feedback_law(t, z, params, state, work, u, log):  # type: ignore[no-untyped-def]
    """u = -K x - state, state += Ts x_1: a two-input law with one integrator."""
    state[0] += params[0] * z[0]
    u[0] = -params[1] * z[0] - state[0]
    u[1] = -params[2] * z[1]
    log[0] = z[0] + z[1]
    return 0


class TwoInputPlant(fotsm.Plant):
    def __init__(self) -> None:
        super().__init__(
            rhs=two_input_rhs, params=np.zeros(0), state_names=["p", "v"], input_names=["thrust", "torque"], name="two-input"
        )


class IntegralFeedback(SampledController):
    def __init__(self, Ts: float) -> None:
        parts = LawParts(
            law=integral_feedback_law,
            params=np.array([Ts, 2.0, 3.0]),
            initial_state=np.array([0.0]),
            work_size=0,
            log_names=("s",),
            n_inputs=2,
            prepare=None,
            prepare_params=np.zeros(0),
            z_size=2,
            state_names=("integral",),
        )
        super().__init__(Ts=Ts, n_states=2, parts=parts, config={"Ts": Ts})


def test_a_multi_input_plant_and_controller_export_and_agree_with_the_engine() -> None:
    plant, controller = TwoInputPlant(), IntegralFeedback(1e-3)
    experiment = fotsm.Experiment(plant, controller, [1.0, -0.5], T=2.0)
    engine = fotsm.simulate(experiment)
    loop = sampled_loop_system(plant, controller)
    assert loop.state_labels == ["p", "v", "controller_integral"]
    assert loop.input_labels == ["d_thrust", "d_torque", "n_p", "n_v"]
    response = control.input_output_response(loop, engine.t, 0.0, [experiment.x0, controller.state])
    np.testing.assert_allclose(response.outputs[:2].T, engine.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(response.outputs[2:4].T, engine.inputs, rtol=0, atol=1e-12)
    joined = control.interconnect(
        [plant_system(plant, 1e-3), controller_system(controller, plant)], inputs=[], outputs=["p", "v"]
    )
    joined_response = control.input_output_response(joined, engine.t, 0.0, [experiment.x0, controller.state])
    np.testing.assert_allclose(joined_response.outputs.T, engine.x, rtol=0, atol=1e-12)
    assert controller_system(controller).output_labels == ["u1", "u2"]


def test_mismatched_or_clashing_systems_are_refused() -> None:
    third_order = fotsm.FOTSMManifold([6, 11, 6], alphas=[1, 1, 1])
    controller = fotsm.ModelFreeController(third_order, k_eta=1.0, gamma=1.0, chi=5.0, Ts=1e-3)
    with pytest.raises(ConfigurationError, match="measures 3 states but the plant has 2"):
        controller_system(controller, fotsm.paper_second_order())
    with pytest.raises(ConfigurationError, match="plant must be a fotsm Plant"):
        plant_system("plant")  # type: ignore[arg-type]
    chain = fotsm.ChainSystem(2)
    clashing = fotsm.Plant(rhs=chain.rhs, params=chain.params, state_names=["s", "x2"], input_names=["u"], name="clash")
    with pytest.raises(ConfigurationError, match="'s' stand twice"):
        sampled_loop_system(clashing, fotsm.paper_case(2).controller)


def test_the_loop_system_runs_the_engines_sensor_and_actuator() -> None:
    experiment = fotsm.paper_case(2, Ts=1e-3).replace(
        T=0.5,
        sensor=fotsm.SensorModel(noise_std=1e-3, resolution=1e-3, delay=2, seed=5),
        actuator=fotsm.ActuatorModel(u_max=4.0, rate_limit=3e3, time_constant=2e-3, computation_delay=True),
    )
    engine = fotsm.simulate(experiment)
    loop = sampled_loop_system(experiment.plant, experiment.controller, sensor=experiment.sensor, actuator=experiment.actuator)
    extra = loop.nstates - 2 - experiment.controller.state.size
    assert extra == 1 + 1 + 3 * 2 + 3 and loop.state_labels[-1] == "actuator2"
    start = [experiment.x0, experiment.controller.state, np.zeros(extra)]
    response = control.input_output_response(loop, engine.t, 0.0, start)
    outputs = dict(zip(loop.output_labels, response.outputs, strict=True))
    np.testing.assert_allclose(outputs["u"], engine.u, rtol=0, atol=1e-12)
    np.testing.assert_allclose(response.outputs[:2].T, engine.x, rtol=0, atol=1e-12)
    assert np.max(np.abs(outputs["u"])) <= 4.0

"""Plants, controllers and the sampled loop of fotsm as python-control systems.

python-control (`import control`, version 0.10) writes a system as `updfcn(t, x, u, params)`
and `outfcn(t, x, u, params)` with named states, inputs and outputs, and `dt` its timebase
(0 for continuous time, Ts for a discrete-time system of sample period Ts):

- `plant_system(plant)`: the plant in continuous time (its states, which are also its
  outputs, and its inputs named as the plant names them); `plant_system(plant, Ts)`: the
  plant sampled with u held over each sample, advanced by its own compiled RK4 sample
  integrator (`Plant.integrate`, the engine's kernel).
- `controller_system(controller, plant)`: the controller at dt = Ts, its internal state
  (`controller.state_names`) as states, the measured state as inputs named as the plant's
  states, u as outputs named as the plant's inputs, so that `control.interconnect` joins the
  two by name.
- `sampled_loop_system(plant, controller, sensor=..., actuator=...)`: the whole sampled loop
  as one discrete-time system, with the loop's sensor and actuator models (`fotsm.SensorModel`,
  `fotsm.ActuatorModel`) if given, which python-control's `input_output_response` runs sample
  by sample exactly as the engine does.

The law updates its state in place; here every update and output function runs it on copies
(`SampledController.evaluate`; the loop's `controller_sample` for the sampled loop), so that
they are pure, as python-control requires: it calls the output function more than once per
sample.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import control
import numpy as np

from fotsm._validation import positive, positive_int, real_number, vector
from fotsm.controllers.base import SampledController
from fotsm.errors import ConfigurationError
from fotsm.kernels.jit import interpreted, is_compiled
from fotsm.kernels.status import Status
from fotsm.simulation.experiment import check_plant_and_controller
from fotsm.simulation.loop import controller_group, controller_sample
from fotsm.simulation.loop_models import ActuatorModel, SensorModel, actuator_state_size
from fotsm.systems.base import Plant

#: Prefix of the loop's inputs added to the plant's inputs (input disturbances).
DISTURBANCE_PREFIX = "d_"
#: Prefix of the loop's inputs added to the measured state (measurement noise).
NOISE_PREFIX = "n_"


def plant_system(plant: Plant, Ts: float | None = None, *, substeps: int = 1, name: str = "plant") -> control.NonlinearIOSystem:
    """The plant as a python-control system: continuous time when `Ts` is None, else sampled.

    Sampled, its update is x(t + Ts) from x(t) with u held, in `substeps` RK4 steps of the
    plant's compiled sample integrator: the plant as the engine advances it. Its outputs are
    its states (the full state is measured).
    """
    _require_plant(plant)
    states, inputs = list(plant.state_names), list(plant.input_names)
    if Ts is None:

        def derivative(t: float, x: np.ndarray, u: np.ndarray, params: dict[str, Any]) -> np.ndarray:
            return plant.dynamics(t, x, u)

        return control.nlsys(derivative, None, states=states, inputs=inputs, outputs=states, dt=0, name=name)
    period, steps = positive("Ts", Ts), positive_int("substeps", substeps)

    def next_state(t: float, x: np.ndarray, u: np.ndarray, params: dict[str, Any]) -> np.ndarray:
        return plant.integrate(t, x, u, period, steps)

    return control.nlsys(next_state, None, states=states, inputs=inputs, outputs=states, dt=period, name=name)


def controller_system(
    controller: SampledController, plant: Plant | None = None, *, name: str = "controller"
) -> control.NonlinearIOSystem:
    """The controller as a discrete-time python-control system with dt = Ts.

    States: the controller's internal state (`controller.state_names`), starting wherever
    the simulation's initial state says (`controller.state` continues a learned controller).
    Inputs: the measured state, named as `plant`'s states (x1..xn without a plant). Outputs:
    u, named as `plant`'s inputs (u, or u1..um, without one). u_k depends on x_k directly
    (a feedthrough), as in the engine: the law runs at each sample on that sample's x.
    """
    state_names, input_names = _signal_names(controller, plant)

    def next_state(t: float, c: np.ndarray, x: np.ndarray, params: dict[str, Any]) -> np.ndarray:
        return controller.evaluate(t, x, c).state

    def output(t: float, c: np.ndarray, x: np.ndarray, params: dict[str, Any]) -> np.ndarray:
        return controller.evaluate(t, x, c).u

    return control.nlsys(
        next_state,
        output,
        states=list(controller.state_names),
        inputs=state_names,
        outputs=input_names,
        dt=controller.Ts,
        name=name,
    )


def sampled_loop_system(
    plant: Plant,
    controller: SampledController,
    *,
    substeps: int = 1,
    sensor: SensorModel | None = None,
    actuator: ActuatorModel | None = None,
    trajectory: int = 0,
    name: str = "sampled loop",
) -> control.NonlinearIOSystem:
    """The sampled closed loop as one discrete-time python-control system, dt = Ts.

    At each sample $t_k$: the sensor measures $x_k + n_k$ and the controller reads its
    measurement (exactly $x_k + n_k$ for the ideal sensor) and gives $u_k$; the plant is
    advanced over the sample with the actuator's output for $u_k$ (exactly $u_k$ for the
    ideal actuator) plus $d_k$ held, by its compiled RK4 sample integrator in `substeps`
    steps: the engine's loop and its loop models' kernels, one call per sample. With
    n = d = 0 and the engine's sample times $t_0 + k T_s$ it follows `fotsm.simulate` sample
    for sample (the sensor's noise is that of the engine's trajectory `trajectory`).

    States: the plant's, then the controller's (named `controller_<name>`), then, when the
    sensor or the actuator is not ideal, theirs (`sensor_sample`, the delay line
    `sensor_line<i>`, `actuator<i>`), which start at 0; start it from
    `[x0, controller.state, zeros]` (python-control stacks a list). Inputs: `d_<u>` added to
    each plant input, then `n_<x>` added to each measured state. Outputs: the plant's states,
    its inputs (the actuator's output, without d) and the controller's logged signals (s, ...).
    """
    check_plant_and_controller(plant, controller)
    steps = positive_int("substeps", substeps)
    sensor = SensorModel() if sensor is None else sensor
    actuator = ActuatorModel() if actuator is None else actuator
    n, m, n_c = plant.n_states, plant.n_inputs, controller.state.size
    sensor_params, actuator_params = sensor.packed(n), actuator.packed(m, controller.Ts)
    n_line = sensor.buffer_size(n)
    sensor_states = [] if sensor.ideal else ["sensor_sample", *(f"sensor_line{i}" for i in range(n_line))]
    actuator_states = [] if actuator.ideal else [f"actuator{i}" for i in range(actuator_state_size(m))]
    delimiter = control.config.defaults["iosys.state_name_delim"]
    states = [
        *plant.state_names,
        *(f"controller{delimiter}{entry}" for entry in controller.state_names),
        *sensor_states,
        *actuator_states,
    ]
    inputs = [*(DISTURBANCE_PREFIX + u for u in plant.input_names), *(NOISE_PREFIX + x for x in plant.state_names)]
    outputs = [*plant.state_names, *plant.input_names, *controller.log_names]
    _require_distinct("outputs", outputs)
    n_sensor = len(sensor_states)
    parts = controller.law_parts()
    uses_prepare, prepare, prepare_params, law, law_params, _ = controller_group(
        parts, parts.law, parts.params, parts.initial_state, parts.prepare_params
    )
    compiled = all(is_compiled(f) for f in (prepare, law))
    run_sample = controller_sample if compiled else interpreted(controller_sample)

    def sample(t: float, state: Any, w: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The loop's measure, control and actuate (`fotsm.simulation.loop.controller_side`) on
        copies: (the plant's input, the next controller and loop-model states, the logs)."""
        state, w = vector("state", state, len(states)), vector("input", w, len(inputs))
        x, following, loop_state = state[:n], state[n : n + n_c].copy(), state[n + n_c :].copy()
        seen = x + w[m:]
        k = int(loop_state[0]) if n_sensor else 0
        u, log, z, measured, applied = (
            np.zeros(m),
            np.full(len(controller.log_names), np.nan),
            np.zeros(parts.z_size),
            np.zeros(n),
            np.zeros(m),
        )
        row = (uses_prepare, prepare, prepare_params[0], law, law_params[0], following, np.zeros(parts.work_size), z, u, log)
        sensing, actuating = (sensor_params, loop_state[1:n_sensor], measured), (actuator_params, loop_state[n_sensor:], applied)
        status = run_sample(k, real_number("t", t), int(trajectory), seen, row, sensing, actuating)
        if status != Status.OK:
            read = seen if sensor.ideal else measured
            raise controller.explain(status, float(t), read, z if uses_prepare else read)
        if n_sensor:
            loop_state[0] = k + 1
        return (u if actuator.ideal else applied), following, loop_state, log

    def next_state(t: float, state: np.ndarray, w: np.ndarray, params: dict[str, Any]) -> np.ndarray:
        applied, following, loop_state, _ = sample(t, state, w)
        advanced = plant.integrate(t, state[:n], applied + w[:m], controller.Ts, steps)
        return np.concatenate([advanced, following, loop_state])

    def output(t: float, state: np.ndarray, w: np.ndarray, params: dict[str, Any]) -> np.ndarray:
        applied, _, _, log = sample(t, state, w)
        return np.concatenate([state[:n], applied, log])

    return control.nlsys(next_state, output, states=states, inputs=inputs, outputs=outputs, dt=controller.Ts, name=name)


def _signal_names(controller: SampledController, plant: Plant | None) -> tuple[list[str], list[str]]:
    """(the measured state's names, the inputs' names): the plant's, or x1..xn and u or u1..um."""
    if not isinstance(controller, SampledController):
        raise ConfigurationError(f"controller must be a fotsm SampledController; got {controller!r}")
    if plant is not None:
        check_plant_and_controller(plant, controller)
        return list(plant.state_names), list(plant.input_names)
    inputs = ["u"] if controller.n_inputs == 1 else [f"u{j}" for j in range(1, controller.n_inputs + 1)]
    return [f"x{i}" for i in range(1, controller.n_states + 1)], inputs


def _require_plant(plant: object) -> None:
    if not isinstance(plant, Plant):
        raise ConfigurationError(f"plant must be a fotsm Plant; got {plant!r}")


def _require_distinct(what: str, names: Sequence[str]) -> None:
    """Refuse a name that stands twice (python-control indexes signals by name)."""
    repeated = sorted({entry for entry in names if list(names).count(entry) > 1})
    if repeated:
        raise ConfigurationError(
            f"the loop's {what} must have distinct names; {', '.join(map(repr, repeated))} stand twice "
            "(rename the plant's states or inputs)"
        )

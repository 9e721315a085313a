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
- `sampled_loop_system(plant, controller)`: the whole sampled loop as one discrete-time
  system, which python-control's `input_output_response` runs sample by sample exactly as
  the engine does.

The law updates its state in place; here every update and output function runs it on copies
(`SampledController.evaluate`), so that they are pure, as python-control requires: it calls
the output function more than once per sample.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import control
import numpy as np

from fotsm._validation import positive, positive_int
from fotsm.controllers.base import SampledController
from fotsm.errors import ConfigurationError
from fotsm.simulation.experiment import check_plant_and_controller
from fotsm.systems.base import Plant

#: Prefix of the loop's inputs added to the plant's inputs (input disturbances).
DISTURBANCE_PREFIX = "d_"
#: Prefix of the loop's inputs added to the measured state (measurement noise).
NOISE_PREFIX = "n_"


def plant_system(
    plant: Plant, Ts: float | None = None, *, substeps: int = 1, name: str = "plant"
) -> control.NonlinearIOSystem:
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
        next_state, output, states=list(controller.state_names), inputs=state_names, outputs=input_names,
        dt=controller.Ts, name=name,
    )


def sampled_loop_system(
    plant: Plant, controller: SampledController, *, substeps: int = 1, name: str = "sampled loop"
) -> control.NonlinearIOSystem:
    """The sampled closed loop as one discrete-time python-control system, dt = Ts.

    At each sample $t_k$: the controller reads $x_k + n_k$ and gives $u_k$; the plant is
    advanced over the sample with $u_k + d_k$ held, by its compiled RK4 sample integrator in
    `substeps` steps: the engine's loop, one call per sample. With n = d = 0 and the engine's
    sample times $t_0 + k T_s$ it follows `fotsm.simulate` sample for sample.

    States: the plant's, then the controller's (named `controller_<name>`); start it from
    `[x0, controller.state]` (python-control stacks a list). Inputs: `d_<u>` added to each
    plant input, then `n_<x>` added to each measured state. Outputs: the plant's states, its
    inputs u (the controller's output, without d) and the controller's logged signals (s, ...).
    """
    check_plant_and_controller(plant, controller)
    steps = positive_int("substeps", substeps)
    n, m = plant.n_states, plant.n_inputs
    delimiter = control.config.defaults["iosys.state_name_delim"]
    states = [*plant.state_names, *(f"controller{delimiter}{entry}" for entry in controller.state_names)]
    inputs = [*(DISTURBANCE_PREFIX + u for u in plant.input_names), *(NOISE_PREFIX + x for x in plant.state_names)]
    outputs = [*plant.state_names, *plant.input_names, *controller.log_names]
    _require_distinct("outputs", outputs)

    def next_state(t: float, state: np.ndarray, w: np.ndarray, params: dict[str, Any]) -> np.ndarray:
        x = state[:n]
        sample = controller.evaluate(t, x + w[m:], state[n:])
        return np.concatenate([plant.integrate(t, x, sample.u + w[:m], controller.Ts, steps), sample.state])

    def output(t: float, state: np.ndarray, w: np.ndarray, params: dict[str, Any]) -> np.ndarray:
        sample = controller.evaluate(t, state[:n] + w[m:], state[n:])
        return np.concatenate([state[:n], sample.u, sample.log])

    return control.nlsys(
        next_state, output, states=states, inputs=inputs, outputs=outputs, dt=controller.Ts, name=name
    )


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

"""Conformance checks for users' own plants and controllers (after gymnasium's `check_env`).

`check_plant` and `check_controller` run a part through what the engine relies on and raise a
`ConfigurationError` that says what is wrong, or return None.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from fotsm._validation import format_array, positive_int, real_number, require_members, vector
from fotsm.controllers.base import ControllerLike
from fotsm.errors import ConfigurationError, FotsmError
from fotsm.simulation.engine import simulate
from fotsm.simulation.experiment import Experiment
from fotsm.systems.base import PlantLike
from fotsm.systems.chain import ChainSystem

#: The most samples `check_controller` runs.
MAX_CHECK_STEPS = 1_000_000


def _problem(what: str, detail: str) -> ConfigurationError:
    return ConfigurationError(f"{what}: {detail}")


def check_plant(plant: Any, x: Any = None, u: Any = None, t: float = 0.0) -> None:
    """Check a plant at (t, x, u) (zeros by default): sizes, a finite rhs that writes every
    entry of dx, determinism, and one RK4 sample that agrees with the rhs to first order."""
    name = f"plant {getattr(plant, 'name', plant)!r}"
    require_members(f"{name} must subclass fotsm.Plant", plant, PlantLike)
    if not isinstance(plant.params, np.ndarray) or plant.params.dtype != np.float64 or not plant.params.flags.c_contiguous:
        raise _problem(name, "params must be a C-contiguous float64 array")
    state = np.zeros(plant.n_states) if x is None else vector("x", x, plant.n_states)
    inputs = np.zeros(plant.n_inputs) if u is None else vector("u", np.atleast_1d(u), plant.n_inputs)
    t = real_number("t", t)
    plant.check(t, state)
    dx = np.full(plant.n_states, np.nan)
    plant.rhs(float(t), state, inputs, plant.params, dx)
    if not np.all(np.isfinite(dx)):
        raise _problem(name, f"rhs left non-finite or unwritten entries in dx = {format_array(dx)} at x = {format_array(state)}")
    if not np.array_equal(plant.dynamics(t, state, inputs), dx):
        raise _problem(name, "rhs is not deterministic: two calls at the same (t, x, u) differ")
    h = 1e-6
    moved = plant.integrate(t, state, inputs, h)
    scale = max(1.0, float(np.max(np.abs(dx))))
    if not np.allclose((moved - state) / h, dx, rtol=1e-3, atol=1e-3 * scale):
        raise _problem(name, "integrate() over a short sample does not follow the rhs")


def check_controller(controller: Any, x: Any = None, t: float = 0.0, n_steps: int = 10, plant: PlantLike | None = None) -> None:
    """Check a controller from the state x (ones by default): finite controls of the right size,
    the same sequence after `reset()`, x left unchanged, and the compiled engine agreeing with
    `step()` over `n_steps` samples on `plant` (by default a chain of integrators, for a
    single-input controller; a multi-input one is run on the engine only with its plant)."""
    name = f"controller {type(controller).__name__}"
    require_members(f"{name} must subclass fotsm.SampledController", controller, ControllerLike)
    parts = controller.law_parts()
    if parts.initial_state.dtype != np.float64 or parts.params.dtype != np.float64:
        raise _problem(name, "its law's params and state must be float64 arrays")
    if not _logs_sliding_variables(parts.log_names, controller.n_inputs):
        raise _problem(
            name,
            f"its logged signals must start with 's' (one input) or hold s1..s{controller.n_inputs} (one per "
            f"input, or none for a law without a sliding variable); got {parts.log_names}",
        )
    state = np.ones(controller.n_states) if x is None else vector("x", x, controller.n_states)
    t, n_steps = real_number("t", t), positive_int("n_steps", n_steps, maximum=MAX_CHECK_STEPS)
    given = state.copy()

    def run() -> list[np.ndarray]:
        controller.reset()
        controls = []
        for k in range(n_steps):
            u = np.atleast_1d(np.array(controller.step(t + k * controller.Ts, state), dtype=np.float64))
            if u.shape != (controller.n_inputs,) or not np.all(np.isfinite(u)):
                raise _problem(name, f"step() returned {format_array(u)}; expected {controller.n_inputs} finite value(s)")
            controls.append(u)
        return controls

    first, second = run(), run()
    if not all(np.array_equal(a, b) for a, b in zip(first, second, strict=True)):
        raise _problem(name, "reset() does not restore the initial state: a second run gives other controls")
    if not np.array_equal(state, given):
        raise _problem(name, "step() modified the measured state it was given")
    if plant is None and controller.n_inputs == 1:
        plant = ChainSystem(controller.n_states)
    if plant is not None:
        _check_engine_agrees(name, controller, plant, state, n_steps)


def _logs_sliding_variables(log_names: tuple[str, ...], n_inputs: int) -> bool:
    """Whether the logged signals give s as results and metrics read it: "s" first for one
    input; s1..sm for m inputs (or nothing logged, for a law without s, such as computed torque)."""
    if n_inputs == 1:
        return bool(log_names) and log_names[0] == "s"
    return not log_names or {f"s{i}" for i in range(1, n_inputs + 1)} <= set(log_names)


def _check_engine_agrees(name: str, controller: Any, plant: PlantLike, state: np.ndarray, n_steps: int) -> None:
    """The engine's controls over `n_steps` samples on `plant` are `step()`'s along its states."""
    experiment = Experiment(plant, controller, state, T=(n_steps - 1) * controller.Ts)
    try:
        engine = simulate(experiment)
    except FotsmError as error:
        raise _problem(name, f"the engine could not run it on {plant.name}: {error}") from None
    controller.reset()
    current = state.copy()
    for k in range(engine.t.size):
        u = np.array(controller.step(engine.t[k], current), dtype=np.float64)
        if not np.allclose(u, engine.u[k], rtol=1e-12, atol=1e-14):
            raise _problem(name, f"the engine and step() disagree at sample {k}: {engine.u[k]} against {u}")
        current = plant.integrate(engine.t[k], current, u, controller.Ts)

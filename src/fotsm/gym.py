"""Any experiment file (or `Experiment`) as a Gymnasium environment: a policy takes the place of
the controller, in the same sampled loop (the `gym` extra: `pip install fotsm[gym]`).

    >>> import gymnasium, fotsm.gym
    >>> env = gymnasium.make("fotsm/Experiment-v0", experiment="examples/paper_case2.toml")
    >>> observation, info = env.reset(seed=1)

At sample $t_k = t_0 + k T_s$ the agent sees the **observation** $y_k$, the state measured
through the experiment's `[sensor]` (noise, quantization, delay: the engine's own kernel;
zeros, with `info["measured"]` False, while a delayed first measurement has not arrived). Its
**action** is the command $u_k$; the `[actuator]` turns it into the input $v_k$ the plant
receives (computation delay, DAC, rate limit, saturation, lag), held over $[t_k, t_{k+1})$
while the plant's own integrator (RK4, `substeps` steps) advances it. The action space is the
actuator's saturation $[u_{\\min}, u_{\\max}]$ (unbounded without one). The **reward** is
stated by `Reward`: by default

$$r_k = -\\big(w_x \\lVert e_{k+1}\\rVert_2^2 + w_u \\lVert v_k \\rVert_2^2\\big)\\, T_s,$$

so that an episode's return approximates $-\\int (w_x \\lVert e\\rVert^2 + w_u \\lVert v\\rVert^2)\\,dt$
whatever Ts is; $e$ is the state, or for a tracking experiment (a joint-space controller)
the tracking errors $e^{(j)}_i = q^{(j)}_i - q^{(j)}_{d,i}(t)$. An episode is **truncated** at
the file's horizon T and **terminated** when the state leaves the divergence bound or
becomes non-finite (`info["status"]` says which; a non-finite state is scored as if each
component sat at the bound, so that the reward stays finite).

`reset(seed=...)` is deterministic: the initial state is the file's `x0`, or drawn by the
environment's generator from the file's `[sweep.system.x0]` distribution when it has one, and
the sensor's noise is keyed by a trajectory index drawn from the same generator
(`options={"x0": ..., "trajectory": ...}` fixes either). `ControllerPolicy` runs the
experiment's own controller as a policy: with it, an episode is `fotsm.simulate()`'s run bit
for bit.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from fotsm._validation import float_array, non_negative
from fotsm.controllers.joint.tracking import tracking_reference
from fotsm.errors import ConfigurationError
from fotsm.files.experiment_file import load_experiment
from fotsm.files.overrides import as_overrides
from fotsm.kernels.status import Status
from fotsm.simulation.engine import DEFAULT_DIVERGENCE_BOUND
from fotsm.simulation.experiment import Experiment
from fotsm.simulation.loop import state_status
from fotsm.simulation.loop_models import Actuator, Sensor
from fotsm.studies.sweep.sampling import SweptParameter, draw

ENV_ID = "fotsm/Experiment-v0"
#: Sensor noise is keyed by a trajectory index below this, drawn at each reset.
TRAJECTORIES = 2**31


@dataclass(frozen=True)
class Reward:
    """$r_k = -(w_x \\lVert e_{k+1}\\rVert_2^2 + w_u \\lVert v_k\\rVert_2^2)\\,T_s$ with
    `state_weight` $w_x$ and `effort_weight` $w_u$ (see the module)."""

    state_weight: float = 1.0
    effort_weight: float = 0.01

    def __post_init__(self) -> None:
        non_negative("state_weight", self.state_weight)
        non_negative("effort_weight", self.effort_weight)

    def __call__(self, error: np.ndarray, applied: np.ndarray, Ts: float) -> float:
        return -float(self.state_weight * (error @ error) + self.effort_weight * (applied @ applied)) * Ts


class ExperimentEnv(gymnasium.Env):
    """An experiment file (or an `Experiment`) as a Gymnasium environment (see the module).

    `experiment`: a .toml file, with `overrides` set as `--set` does, or an `Experiment`.
    `reward`: a `Reward`, or any `reward(error, applied, Ts) -> float`.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 (gymnasium's own class attribute)

    def __init__(
        self,
        experiment: str | Path | Experiment,
        *,
        overrides: Mapping[str, Any] | Iterable[str] | None = None,
        reward: Callable[[np.ndarray, np.ndarray, float], float] | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ConfigurationError(f"render_mode must be None: fotsm's environments draw nothing; got {render_mode!r}")
        self.initial_states: SweptParameter | None = None
        self.bound = DEFAULT_DIVERGENCE_BOUND
        if isinstance(experiment, Experiment):
            if overrides:
                raise ConfigurationError("overrides apply to an experiment file; an Experiment is changed by its replace()")
            self.experiment = experiment
        else:
            loaded, self.experiment = load_experiment(experiment, as_overrides(overrides))
            config = loaded.config
            self.bound = config.simulation.divergence_bound
            if config.sweep is not None and config.sweep.system.x0 is not None:
                self.initial_states = SweptParameter(
                    "system.x0", list(config.system.x0), len(config.system.x0), config.sweep.system.x0
                )
        self.reward_function = Reward() if reward is None else reward
        run = self.experiment
        plant = run.plant
        self.n_states, self.n_inputs = plant.n_states, plant.n_inputs
        self.reference = tracking_reference(run.controller)
        self.n_samples = run.n_samples()
        low, high = run.actuator.limits(self.n_inputs)
        self.action_space = gymnasium.spaces.Box(low, high, (self.n_inputs,), np.float64)
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (self.n_states,), np.float64)
        self.x = np.array(run.x0, dtype=np.float64)
        self.stages = np.empty((5, self.n_states))
        self.k = 0
        self.sensor = Sensor(run.sensor, self.n_states)
        self.actuator = Actuator(run.actuator, self.n_inputs, run.Ts)

    @property
    def t(self) -> float:
        """The time of the current sample."""
        return float(self.experiment.t0 + self.k * self.experiment.Ts)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode at sample 0: the initial state (see the module) and the first
        observation."""
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"x0", "trajectory"}
        if unknown:
            raise ConfigurationError(f"reset options must be x0 and/or trajectory; got {', '.join(sorted(unknown))}")
        run = self.experiment
        if "x0" in options:
            x0 = Experiment(run.plant, run.controller, options["x0"], run.T).x0  # checked as an experiment's
        elif self.initial_states is not None:
            x0 = draw(self.initial_states, self.np_random, 1)[0]
        else:
            x0 = run.x0
        self.x = np.array(x0, dtype=np.float64)
        run.plant.check(run.t0, self.x)
        trajectory = int(options.get("trajectory", self.np_random.integers(TRAJECTORIES)))
        self.sensor = Sensor(run.sensor, self.n_states, trajectory)
        self.actuator.reset()
        self.k = 0
        observation, measured = self._observe()
        return observation, {"t": self.t, "x": self.x.copy(), "measured": measured, "trajectory": trajectory}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply the command `action` over one sample period; the next observation, the
        reward, terminated (diverged or non-finite), truncated (the horizon reached), info."""
        command = float_array("action", action, (self.n_inputs,), "the commanded inputs")
        if not np.all(np.isfinite(command)):
            raise ConfigurationError(f"action must be {self.n_inputs} finite number(s); got {action!r}")
        run = self.experiment
        applied = np.array(self.actuator.apply(command), dtype=np.float64).reshape(self.n_inputs)
        run.plant.advance(self.t, self.x, applied, run.plant.params, run.Ts, run.substeps, self.stages)
        self.k += 1
        status = Status(int(state_status(self.x, self.bound)))
        observation, measured = self._observe() if status == Status.OK else (np.zeros(self.n_states), False)
        finite = status != Status.NONFINITE_STATE
        error = self.error() if finite else np.full(self.n_states, self.bound)  # scored as if at the bound
        reward = float(self.reward_function(error, applied, run.Ts))
        info = {"t": self.t, "x": self.x.copy(), "applied": applied, "measured": measured, "status": status.name}
        return observation, reward, status != Status.OK, self.k + 1 >= self.n_samples, info

    def error(self) -> np.ndarray:
        """What the reward weighs: the state, or a tracking experiment's errors against its
        reference (block j of the state less the reference's j-th derivative)."""
        if self.reference is None:
            return self.x.copy()
        m = self.reference.size
        return self.x - np.concatenate([self.reference.evaluate(self.t, order) for order in range(self.n_states // m)])

    def _observe(self) -> tuple[np.ndarray, bool]:
        measured = self.sensor.measure(self.x)
        return (np.zeros(self.n_states), False) if measured is None else (measured.copy(), True)


class ControllerPolicy:
    """The experiment's own controller as a policy of its environment: the action is
    `controller.step(t, observation)`, and 0 while no measurement has arrived (as in the
    engine's loop). Call `reset()` with each episode."""

    def __init__(self, env: gymnasium.Env) -> None:
        base = env.unwrapped
        if not isinstance(base, ExperimentEnv):
            raise ConfigurationError(f"ControllerPolicy takes a fotsm environment; got {type(base).__name__}")
        self.controller = base.experiment.controller

    def reset(self) -> None:
        """The controller back to its initial state."""
        self.controller.reset()

    def __call__(self, observation: np.ndarray, info: Mapping[str, Any]) -> np.ndarray:
        if not info["measured"]:
            return np.zeros(self.controller.n_inputs)
        return np.atleast_1d(np.asarray(self.controller.step(info["t"], observation), dtype=np.float64)).copy()


if ENV_ID not in gymnasium.envs.registry:
    gymnasium.register(id=ENV_ID, entry_point="fotsm.gym:ExperimentEnv")

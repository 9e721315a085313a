"""An experiment: a plant, a controller, an initial state and a horizon."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fotsm._validation import (
    Replaceable,
    positive,
    positive_int,
    real_number,
    require_members,
    vector,
)
from fotsm.controllers.base import ControllerLike
from fotsm.errors import ConfigurationError
from fotsm.simulation.loop_models import ActuatorModel, SensorModel
from fotsm.systems.base import PlantLike


@dataclass(frozen=True, eq=False)
class Experiment(Replaceable):
    """What `simulate` runs: `plant` from `x0` at `t0` for `T` seconds under `controller`.

    The controller carries the sample period Ts (the only place it is stored); `substeps` is
    the number of RK4 steps per sample. `description` is free text for reports. `sensor` and
    `actuator` are the loop's measurement and actuation (`fotsm.SensorModel`,
    `fotsm.ActuatorModel`; ideal by default).
    """

    plant: PlantLike
    controller: ControllerLike
    x0: Any
    T: float
    t0: float = 0.0
    substeps: int = 1
    name: str = "experiment"
    description: str = ""
    sensor: SensorModel = field(default_factory=SensorModel)
    actuator: ActuatorModel = field(default_factory=ActuatorModel)

    def __post_init__(self) -> None:
        check_plant_and_controller(self.plant, self.controller)
        object.__setattr__(self, "x0", vector("x0", self.x0, self.plant.n_states))
        object.__setattr__(self, "T", positive("T", self.T))
        object.__setattr__(self, "t0", real_number("t0", self.t0))
        object.__setattr__(self, "substeps", positive_int("substeps", self.substeps))
        if not isinstance(self.sensor, SensorModel):
            raise ConfigurationError(f"sensor must be a fotsm.SensorModel; got {self.sensor!r}")
        if not isinstance(self.actuator, ActuatorModel):
            raise ConfigurationError(f"actuator must be a fotsm.ActuatorModel; got {self.actuator!r}")
        self.sensor.packed(self.plant.n_states)  # per-state values must fit the plant
        self.actuator.packed(self.plant.n_inputs, self.Ts)

    @property
    def Ts(self) -> float:
        """The controller's sample period."""
        return float(self.controller.Ts)

    def n_samples(self, T: float | None = None, Ts: float | None = None) -> int:
        """Samples t_0 .. t_N with $t_k = t_0 + k T_s$ and N = floor(T / Ts)."""
        horizon = self.T if T is None else T
        period = self.Ts if Ts is None else Ts
        return int(np.floor(horizon / period + 1e-9)) + 1


def check_plant_and_controller(plant: Any, controller: Any) -> None:
    """Raise a `ConfigurationError` unless `plant` is a Plant and `controller` a
    SampledController for it (the same number of states and of inputs)."""
    require_members("plant must be a fotsm Plant", plant, PlantLike)
    require_members("controller must be a fotsm SampledController", controller, ControllerLike)
    if controller.n_states != plant.n_states:
        raise ConfigurationError(f"the controller measures {controller.n_states} states but the plant has {plant.n_states}")
    if controller.n_inputs != plant.n_inputs:
        raise ConfigurationError(f"the controller drives {controller.n_inputs} inputs but the plant has {plant.n_inputs}")

"""An experiment: a plant, a controller, an initial state and a horizon."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fotsm._validation import (
    MAX_SUBSTEPS,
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

#: The most samples a run takes: k Ts is exact for k below 2**53.
MAX_SAMPLES = 2**53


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
        object.__setattr__(self, "substeps", positive_int("substeps", self.substeps, maximum=MAX_SUBSTEPS))
        if not isinstance(self.sensor, SensorModel):
            raise ConfigurationError(f"sensor must be a fotsm.SensorModel; got {self.sensor!r}")
        if not isinstance(self.actuator, ActuatorModel):
            raise ConfigurationError(f"actuator must be a fotsm.ActuatorModel; got {self.actuator!r}")
        self.sensor.packed(self.plant.n_states)  # per-state values must fit the plant
        self.actuator.packed(self.plant.n_inputs, self.Ts)
        self.n_samples()  # a horizon of too many samples is refused now, in one line

    @property
    def Ts(self) -> float:
        """The controller's sample period."""
        return float(self.controller.Ts)

    def n_samples(self, T: float | None = None, Ts: float | None = None) -> int:
        """Samples t_0 .. t_N with $t_k = t_0 + k T_s$ and N = floor(T / Ts), at most
        `MAX_SAMPLES` (else a `ConfigurationError` naming T and Ts)."""
        return sample_count(self.T if T is None else T, self.Ts if Ts is None else Ts, self.t0)


def sample_count(T: float, Ts: float, t0: float = 0.0) -> int:
    """N + 1: the samples t_0 .. t_N of a run of horizon T at sample period Ts, N = floor(T /
    Ts); a `ConfigurationError` naming T and Ts beyond `MAX_SAMPLES`."""
    steps = T / Ts
    if not (math.isfinite(steps) and steps < MAX_SAMPLES and math.isfinite(t0 + T)):
        raise ConfigurationError(
            f"T = {T:g} s at Ts = {Ts:g} s from t0 = {t0:g} s makes {steps:.3g} samples; at most "
            f"{MAX_SAMPLES:.3g} (2**53, so that every sample time t0 + k Ts is exact): give a shorter T or a longer Ts"
        )
    return int(np.floor(steps + 1e-9)) + 1


def check_plant_and_controller(plant: Any, controller: Any) -> None:
    """Raise a `ConfigurationError` unless `plant` is a Plant and `controller` a
    SampledController for it (the same number of states and of inputs)."""
    require_members("plant must be a fotsm Plant", plant, PlantLike)
    require_members("controller must be a fotsm SampledController", controller, ControllerLike)
    if controller.n_states != plant.n_states:
        raise ConfigurationError(f"the controller measures {controller.n_states} states but the plant has {plant.n_states}")
    if controller.n_inputs != plant.n_inputs:
        raise ConfigurationError(f"the controller drives {controller.n_inputs} inputs but the plant has {plant.n_inputs}")

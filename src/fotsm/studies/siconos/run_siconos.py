"""Siconos's linear sliding mode controllers on a double integrator with a matched disturbance.

Run by the *system* python3 (Debian's `python3-siconos`), not fotsm's: it imports only numpy and
siconos. It reads one JSON object on stdin,

    {"c": ..., "K": ..., "Ts": ..., "h": ..., "T": ..., "x0": [x1, x2],
     "disturbance": [bias, amplitude, omega]}

runs `siconos.control.controller.LinearSMC` (implicit: the sign taken of the predicted
sigma_{k+1}, a relay problem solved each sample; Huber, Acary and Brogliato 2016) and
`ExplicitLinearSMC` on x1' = x2, x2' = u + d(t), d(t) = bias + amplitude sin(omega t), with the
surface sigma = c x1 + x2, the gain alpha = K, the plant integrated by Siconos's zero-order hold
at step h and the controller at sample period Ts, and prints one JSON object: per controller the
samples t_k, x1, x2 and the u computed at t_k.
"""

from __future__ import annotations

import json
import sys

import numpy as np
from siconos.control.controller import ExplicitLinearSMC, LinearSMC  # type: ignore[import-not-found]
from siconos.control.sensor import LinearSensor  # type: ignore[import-not-found]
from siconos.control.simulation import ControlZOHSimulation  # type: ignore[import-not-found]
from siconos.kernel import FirstOrderLinearDS  # type: ignore[import-not-found]


def run(controller: type, spec: dict) -> dict:
    """One closed loop of `controller` (a Siconos linear SMC class) on the spec's plant."""
    bias, amplitude, omega = spec["disturbance"]

    class DisturbedDoubleIntegrator(FirstOrderLinearDS):
        def computeb(self, time: float) -> None:
            self.setbPtr([0.0, bias + amplitude * np.sin(omega * time)])

    plant = DisturbedDoubleIntegrator(list(spec["x0"]), np.array([[0.0, 1.0], [0.0, 0.0]]))
    plant.setbPtr([0.0, 0.0])
    simulation = ControlZOHSimulation(0.0, spec["T"], spec["h"])
    simulation.setSaveOnlyMainSimulation(True)
    simulation.addDynamicalSystem(plant)
    sensor = LinearSensor(plant, np.eye(2))
    simulation.addSensor(sensor, spec["Ts"])
    actuator = controller(sensor)
    actuator.setCsurface([[spec["c"], 1.0]])
    actuator.setB([[0.0], [1.0]])
    actuator.setAlpha(spec["K"])
    simulation.addActuator(actuator, spec["Ts"])
    simulation.initialize()
    simulation.run()
    data = np.array(simulation.data())
    every = round(spec["Ts"] / spec["h"])
    samples = data[::every]
    return {"t": samples[:, 0].tolist(), "x1": samples[:, 1].tolist(), "x2": samples[:, 2].tolist(), "u": samples[:, 3].tolist()}


def main() -> None:
    spec = json.load(sys.stdin)
    json.dump({"implicit": run(LinearSMC, spec), "explicit": run(ExplicitLinearSMC, spec)}, sys.stdout)


if __name__ == "__main__":
    main()

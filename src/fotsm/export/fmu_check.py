"""The checks of an exported FMU by an independent tool, FMPy (pip `fmpy`):

1. `fmpy.validation.validate_fmu`: the model description and the binary as FMPy reads them;
2. open loop: FMPy's own simulation (`fmpy.simulate_fmu`) fed the states of a `simulate()` run
   as the FMU's inputs, against `step()` fed the same states. FMPy records the outputs before it
   applies the inputs of the same communication point, so its row k + 1 holds the u of sample k;
3. closed loop: the FMU, driven through FMPy's `FMU2Slave` one sample per doStep, in the SIL
   closed loop (`verify.closed_loop`: the experiment's plant, sensor and actuator) beside the
   engine's run.
"""

from __future__ import annotations

import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fotsm.controllers.base import SampledController
from fotsm.errors import ConfigurationError
from fotsm.export.fmu import FmuExport, variables
from fotsm.export.verify import LoopOutcome, closed_loop, engine_run
from fotsm.simulation.experiment import Experiment


class FmuController:
    """An FMU driven by FMPy's FMU2Slave with the interface the SIL closed loop uses
    (`reset`, `step(t, x) -> status`, `u`, `log`): each step sets the inputs and runs one
    doStep of one sample period from t."""

    def __init__(self, export: FmuExport) -> None:
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.export = export
        description = read_model_description(str(export.fmu))
        self._Ts = float(description.defaultExperiment.stepSize)
        self._references = {v.name: v.valueReference for v in description.modelVariables}
        law = export.files.law
        self._x = [self._references[f"x[{i + 1}]"] for i in range(law.n_states)]
        self._outputs = [self._references[name] for name, causality, kind, _ in variables(export.files) if kind == "Real"][
            law.n_states :
        ]
        self._n_inputs = law.n_inputs
        self._slave = FMU2Slave(
            guid=description.guid,
            unzipDirectory=extract(str(export.fmu)),
            modelIdentifier=description.coSimulation.modelIdentifier,
            instanceName="fotsm",
        )
        self._slave.instantiate()
        self._started = False
        self._values = np.zeros(len(self._outputs))

    def reset(self) -> None:
        """fmi2Reset, then a new experiment from t = 0."""
        if self._started:
            self._slave.reset()
        self._slave.setupExperiment(startTime=0.0)
        self._slave.enterInitializationMode()
        self._slave.exitInitializationMode()
        self._started = True

    def step(self, t: float, x: np.ndarray) -> int:
        """One sample: the inputs x, doStep(t, Ts); the status output."""
        if not self._started:
            self.reset()
        self._slave.setReal(self._x, [float(v) for v in x])
        self._slave.doStep(currentCommunicationPoint=float(t), communicationStepSize=self._Ts)
        self._values = np.array(self._slave.getReal(self._outputs))
        return int(self._slave.getInteger([self._references["status"]])[0])

    @property
    def u(self) -> np.ndarray:
        """The control output."""
        return self._values[: self._n_inputs].copy()

    @property
    def log(self) -> np.ndarray:
        """The logged signals' outputs."""
        return self._values[self._n_inputs :].copy()

    def close(self) -> None:
        """fmi2Terminate and fmi2FreeInstance."""
        if self._started:
            self._slave.terminate()
        self._slave.freeInstance()


@dataclass(frozen=True)
class FmuCheck:
    """FMPy's validation problems (none is a pass), the open loop's count of samples where
    FMPy's u equals `step()`'s bit for bit, and the closed loop with FMPy as the master."""

    problems: tuple[str, ...]
    samples: int
    identical: int
    max_difference: float
    loop: LoopOutcome | None

    precision: str

    @property
    def passed(self) -> bool:
        """No problem; in double precision every u bit-identical and the closed loop the
        engine's run to the last bit; in single precision the closed loop ran to its end."""
        if self.problems:
            return False
        if self.precision == "single":
            return self.loop is None or self.loop.stopped < 0
        return self.identical == self.samples and (self.loop is None or self.loop.max_state_difference == 0)

    def as_dict(self) -> dict[str, Any]:
        return {
            "passed": self.passed,
            "precision": self.precision,
            "fmpy_validation_problems": list(self.problems),
            "open_loop": {"samples": self.samples, "bit_identical_u": self.identical, "max_u_difference": self.max_difference},
            "closed_loop": None if self.loop is None else self.loop.as_dict(),
        }


def open_loop(export: FmuExport, controller: SampledController, experiment: Experiment) -> tuple[int, int, float]:
    """FMPy's `simulate_fmu` of the FMU with the states of a `simulate()` run as its inputs,
    against `step()` on the same states: (samples, bit-identical u, largest |difference|)."""
    from fmpy import simulate_fmu

    run = engine_run(experiment)
    columns = [("time", np.float64)] + [(f"x[{i + 1}]", np.float64) for i in range(run.x.shape[1])]
    signals = np.zeros(run.t.size, dtype=columns)
    signals["time"] = run.t
    for i in range(run.x.shape[1]):
        signals[f"x[{i + 1}]"] = run.x[:, i]
    names = [f"u[{i + 1}]" for i in range(controller.n_inputs)]
    Ts = controller.Ts
    result = simulate_fmu(
        str(export.fmu), input=signals, output=names, step_size=Ts, output_interval=Ts, stop_time=float(run.t[-1])
    )
    python = controller.replace()
    python.state = controller.state
    ours = np.array([np.atleast_1d(python.step(float(run.t[k]), run.x[k])).copy() for k in range(run.t.size - 1)])
    theirs = np.column_stack([result[name] for name in names])[1 : ours.shape[0] + 1]
    if theirs.shape != ours.shape:
        raise ConfigurationError(f"FMPy recorded {theirs.shape[0]} samples of u; the run has {ours.shape[0]}")
    same = np.all(theirs == ours, axis=1)
    return int(same.size), int(np.count_nonzero(same)), float(np.max(np.abs(theirs - ours))) if same.size else 0.0


def check_fmu(export: FmuExport, controller: SampledController, experiment: Experiment | None = None) -> FmuCheck:
    """The three checks (open and closed loop only with an experiment)."""
    from fmpy.validation import validate_fmu

    problems = tuple(validate_fmu(str(export.fmu)))
    if experiment is None:
        return FmuCheck(problems, 0, 0, 0.0, None, export.files.precision.name)
    samples, identical, difference = open_loop(export, controller, experiment)
    master = FmuController(export)
    try:
        loop = closed_loop(experiment, master)  # type: ignore[arg-type]
    finally:
        master.close()
    return FmuCheck(problems, samples, identical, difference, loop, export.files.precision.name)


def defined_functions(binary: Path) -> set[str]:
    """The fmi2 functions that the FMU's shared library exports (nm -D)."""
    listed = subprocess.run(["nm", "-D", "--defined-only", str(binary)], capture_output=True, text=True, check=True).stdout
    return {line.split()[-1] for line in listed.splitlines() if line.split()[-1].startswith("fmi2")}

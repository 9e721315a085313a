"""The checks of an exported FMU by an independent tool, FMPy (pip `fmpy`):

1. `fmpy.validation.validate_fmu`: the model description and the binary as FMPy reads them;
2. open loop: FMPy's own simulation (`fmpy.simulate_fmu`) fed the states of a `simulate()` run
   as the FMU's inputs, against `step()` fed the same states. FMPy records the outputs before it
   applies the inputs of the same communication point, so its row k + 1 holds the u of sample k.
   Then again with every tunable parameter changed (FMPy's start values) against the controller
   on the same parameters (`SampledController.with_law_params`);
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
from fotsm.export.files import exported_design
from fotsm.export.fmu import FmuExport, tunable_names, variables
from fotsm.export.verify import LoopOutcome, closed_loop, engine_run
from fotsm.simulation.experiment import Experiment


class FmuController:
    """An FMU driven by FMPy's FMU2Slave or FMU3Slave with the interface the SIL closed loop
    uses (`reset`, `step(t, x) -> status`, `u`, `log`): each step sets the inputs and runs one
    doStep of one sample period from t."""

    def __init__(self, export: FmuExport) -> None:
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        from fmpy.fmi3 import FMU3Slave

        self.export = export
        description = read_model_description(str(export.fmu))
        self._Ts = float(description.defaultExperiment.stepSize)
        self._references = {v.name: v.valueReference for v in description.modelVariables}
        law = export.files.law
        self._x = [self._references[f"x[{i + 1}]"] for i in range(law.n_states)]
        self._outputs = [v.reference for v in variables(export.files, export.fmi) if v.causality == "output" and v.kind == "Real"]
        self._n_inputs = law.n_inputs
        slave = FMU2Slave if export.fmi == 2 else FMU3Slave
        self._slave = slave(
            guid=description.guid,
            unzipDirectory=extract(str(export.fmu)),
            modelIdentifier=description.coSimulation.modelIdentifier,
            instanceName="fotsm",
        )
        self._slave.instantiate()
        self._started = False
        self._values = np.zeros(len(self._outputs))

    def reset(self) -> None:
        """fmi2Reset/fmi3Reset, then a new experiment from t = 0."""
        if self._started:
            self._slave.reset()
        if self.export.fmi == 2:
            self._slave.setupExperiment(startTime=0.0)
            self._slave.enterInitializationMode()
        else:
            self._slave.enterInitializationMode(startTime=0.0)
        self._slave.exitInitializationMode()
        self._started = True

    def step(self, t: float, x: np.ndarray) -> int:
        """One sample: the inputs x, doStep(t, Ts); the status output."""
        if not self._started:
            self.reset()
        self._set(self._x, [float(v) for v in x])
        self._slave.doStep(currentCommunicationPoint=float(t), communicationStepSize=self._Ts)
        self._values = np.array(self._get(self._outputs))
        status = [self._references["status"]]
        return int((self._slave.getInteger(status) if self.export.fmi == 2 else self._slave.getInt32(status))[0])

    def _set(self, references: list[int], values: list[float]) -> None:
        (self._slave.setReal if self.export.fmi == 2 else self._slave.setFloat64)(references, values)

    def _get(self, references: list[int]) -> list[float]:
        return list((self._slave.getReal if self.export.fmi == 2 else self._slave.getFloat64)(references))

    def set_parameters(self, values: dict[str, float]) -> None:
        """fmi2SetReal/fmi3SetFloat64 of the FMU's parameters by name (`{"gain": 50.0, "beta[1]": 12.0}`): the
        tunable ones apply from the next sample; FMPy raises on any other."""
        unknown = sorted(set(values) - set(self._references))
        if unknown:
            raise ConfigurationError(f"the FMU has no variable {', '.join(map(repr, unknown))}")
        self._set([self._references[name] for name in values], [float(v) for v in values.values()])

    def parameters(self, names: list[str]) -> list[float]:
        """fmi2GetReal/fmi3GetFloat64 of the FMU's parameters `names`."""
        return self._get([self._references[name] for name in names])

    @property
    def u(self) -> np.ndarray:
        """The control output."""
        return self._values[: self._n_inputs].copy()

    @property
    def log(self) -> np.ndarray:
        """The logged signals' outputs."""
        return self._values[self._n_inputs :].copy()

    def save(self) -> Any:
        """A new FMU state holding the instance as it is (fmi2GetFMUstate/fmi3GetFMUState)."""
        return self._slave.getFMUstate() if self.export.fmi == 2 else self._slave.getFMUState()

    def restore(self, state: Any) -> None:
        """The instance set to a saved FMU state."""
        (self._slave.setFMUstate if self.export.fmi == 2 else self._slave.setFMUState)(state)

    def serialize(self, state: Any) -> bytes:
        """A saved FMU state as bytes."""
        return bytes((self._slave.serializeFMUstate if self.export.fmi == 2 else self._slave.serializeFMUState)(state))

    def deserialize(self, serialized: bytes) -> Any:
        """A new FMU state from `serialize`'s bytes."""
        return (self._slave.deSerializeFMUstate if self.export.fmi == 2 else self._slave.deserializeFMUState)(serialized)

    def free(self, state: Any) -> None:
        """Free a saved FMU state."""
        (self._slave.freeFMUstate if self.export.fmi == 2 else self._slave.freeFMUState)(state)

    def close(self) -> None:
        """Terminate and free the instance."""
        if self._started:
            self._slave.terminate()
        self._slave.freeInstance()


#: The tuned open loop's change of every tunable parameter, relative: small, so that the law
#: stays the design's, but enough to change u's last bits at every sample.
TUNING = 1e-6


@dataclass(frozen=True)
class OpenLoop:
    """FMPy's simulation fed the states of a fotsm run, against `step()` fed the same states:
    the samples, how many u are bit-identical, the largest |difference|; for a tuned run, at
    how many samples u differs from the untuned step()'s (the tuning took effect)."""

    samples: int
    identical: int
    max_difference: float
    changed: int = 0

    def as_dict(self) -> dict[str, Any]:
        return {
            "samples": self.samples,
            "bit_identical_u": self.identical,
            "max_u_difference": self.max_difference,
            "u_changed_by_tuning": self.changed,
        }


@dataclass(frozen=True)
class FmuCheck:
    """FMPy's validation problems (none is a pass), the open loop with the parameters at
    export and with every tunable one changed (FMPy's start values, against
    `SampledController.with_law_params`), and the closed loop with FMPy as the master."""

    problems: tuple[str, ...]
    opened: OpenLoop | None
    tuned: OpenLoop | None
    loop: LoopOutcome | None
    precision: str

    @property
    def passed(self) -> bool:
        """No problem; in double precision every u bit-identical (tuned too, and the tuning
        changed u) and the closed loop the engine's run to the last bit; in single precision
        the closed loop ran to its end."""
        if self.problems:
            return False
        if self.precision == "single":
            return self.loop is None or self.loop.stopped < 0
        runs = [run for run in (self.opened, self.tuned) if run is not None]
        tuned = self.tuned is None or self.tuned.changed > 0
        return (
            all(run.identical == run.samples for run in runs)
            and tuned
            and (self.loop is None or self.loop.max_state_difference == 0)
        )

    def as_dict(self) -> dict[str, Any]:
        return {
            "passed": self.passed,
            "precision": self.precision,
            "fmpy_validation_problems": list(self.problems),
            "open_loop": None if self.opened is None else self.opened.as_dict(),
            "tuned_open_loop": None if self.tuned is None else {"relative_change": TUNING, **self.tuned.as_dict()},
            "closed_loop": None if self.loop is None else self.loop.as_dict(),
        }


def open_loop(export: FmuExport, controller: SampledController, experiment: Experiment, tuning: float = 0.0) -> OpenLoop:
    """FMPy's `simulate_fmu` of the FMU with the states of a `simulate()` run as its inputs,
    against `step()` on the same states. With `tuning`, every tunable parameter is started at
    its value times (1 + tuning) (FMPy's `start_values`), and the reference is the controller
    on those parameters (`with_law_params`)."""
    from fmpy import simulate_fmu

    run = engine_run(experiment)
    columns = [("time", np.float64)] + [(f"x[{i + 1}]", np.float64) for i in range(run.x.shape[1])]
    signals = np.zeros(run.t.size, dtype=columns)
    signals["time"] = run.t
    for i in range(run.x.shape[1]):
        signals[f"x[{i + 1}]"] = run.x[:, i]
    names = [f"u[{i + 1}]" for i in range(controller.n_inputs)]
    params = controller.law_parts().params.copy()
    start_values = {name: float(params[entry] * (1.0 + tuning)) for name, entry in tunable_names(export.files).items()}
    for name, entry in tunable_names(export.files).items():
        params[entry] = start_values[name]
    Ts = controller.Ts
    result = simulate_fmu(
        str(export.fmu),
        input=signals,
        output=names,
        step_size=Ts,
        output_interval=Ts,
        stop_time=float(run.t[-1]),
        start_values=start_values if tuning else {},
    )
    ours = _steps(controller, params, run.t, run.x)
    theirs = np.column_stack([result[name] for name in names])[1 : ours.shape[0] + 1]
    if theirs.shape != ours.shape:
        raise ConfigurationError(f"FMPy recorded {theirs.shape[0]} samples of u; the run has {ours.shape[0]}")
    same = np.all(theirs == ours, axis=1)
    untuned = _steps(controller, controller.law_parts().params, run.t, run.x) if tuning else ours
    changed = int(np.count_nonzero(np.any(ours != untuned, axis=1)))
    difference = float(np.max(np.abs(theirs - ours))) if same.size else 0.0
    return OpenLoop(int(same.size), int(np.count_nonzero(same)), difference, changed)


def _steps(controller: SampledController, params: np.ndarray, t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """u of `step()` of a fresh copy of `controller` in its state, on the packed parameters
    `params`, fed x[k] at t[k] (all but the last)."""
    python = controller.replace()
    python.state = controller.state
    python = python.with_law_params(params)
    return np.array([np.atleast_1d(python.step(float(t[k]), x[k])).copy() for k in range(t.size - 1)])


def check_fmu(export: FmuExport, controller: SampledController, experiment: Experiment | None = None) -> FmuCheck:
    """The checks (the open loops and the closed loop only with an experiment), against the
    design the FMU was exported from (`exported_design`: frozen weights where it has them)."""
    from fmpy.validation import validate_fmu

    problems = tuple(validate_fmu(str(export.fmu)))
    controller = exported_design(export.files, controller)
    if experiment is None:
        return FmuCheck(problems, None, None, None, export.files.precision.name)
    experiment = experiment.replace(controller=controller)
    opened = open_loop(export, controller, experiment)
    tuned = open_loop(export, controller, experiment, TUNING) if tunable_names(export.files) else None
    master = FmuController(export)
    try:
        loop = closed_loop(experiment, master)  # type: ignore[arg-type]
    finally:
        master.close()
    return FmuCheck(problems, opened, tuned, loop, export.files.precision.name)


def defined_functions(binary: Path) -> set[str]:
    """The fmi2 or fmi3 functions that the FMU's shared library exports (nm -D)."""
    listed = subprocess.run(["nm", "-D", "--defined-only", str(binary)], capture_output=True, text=True, check=True).stdout
    return {line.split()[-1] for line in listed.splitlines() if line.split()[-1].startswith(("fmi2", "fmi3"))}

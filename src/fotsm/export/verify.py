"""Software in the loop: the emitted C against the controller's own `step()`.

- Open loop: the C library (host compiler, called through cffi) and `step()` (by way of
  `evaluate`, the same compiled law from a given state) are fed the same samples, the
  measurements of a `simulate()` run and random excursions (with non-finite ones among them),
  and their u, status and s are compared sample by sample. In double precision each u should
  be bit-identical; a sample where s has another sign is counted apart (a flipped switching
  sign is a fault to explain, never a tolerance).
- Closed loop: the C controller in the law slot of the engine's own loop
  (`fotsm.simulation.loop`, interpreted: the experiment's plant, sensor and actuator, the
  same kernels); its band and convergence time against the engine's run.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fotsm.controllers.base import LawParts, SampledController
from fotsm.controllers.joint.tracking import TrackingController
from fotsm.errors import FotsmError, SimulationError
from fotsm.export.program import CFiles
from fotsm.export.toolchains import build_shared
from fotsm.kernels.status import Status
from fotsm.metrics.convergence import convergence_time, residual_band
from fotsm.metrics.tracking import angle_error_result
from fotsm.simulation.engine import PreparedRun, simulate
from fotsm.simulation.experiment import Experiment
from fotsm.simulation.loop_models import Sensor
from fotsm.simulation.result import SimulationResult

#: Random excursions per verification, and how often one of them is not finite.
EXCURSIONS = 2000
NONFINITE_EVERY = 97


class CController:
    """The emitted code loaded from a shared library: `step(t, x) -> status`, `u`, `log`,
    `flat_state()` (the state struct's values in `state_names` order)."""

    def __init__(self, files: CFiles, library: Path) -> None:
        import cffi  # type: ignore[import-untyped]

        self.files = files
        self.ffi = cffi.FFI()
        self.ffi.cdef(files.declarations)
        self.lib = self.ffi.dlopen(str(library))
        name = files.name
        self.state = self.ffi.new(f"{name}_state *")
        self._x = self.ffi.new(f"{name}_real[]", max(files.law.n_states, 1))
        self._u = self.ffi.new(f"{name}_real[]", files.law.n_inputs)
        self._step = getattr(self.lib, f"{name}_step")
        self._flat = self.ffi.cast(f"{name}_real *", self.state)
        getattr(self.lib, f"{name}_init")(self.state)

    def reset(self) -> None:
        """NAME_reset."""
        getattr(self.lib, f"{self.files.name}_reset")(self.state)

    def step(self, t: float, x: np.ndarray) -> int:
        """NAME_step at (t, x); the status."""
        for i, value in enumerate(x):
            self._x[i] = float(value)
        return int(self._step(self.state, float(t), self._x, self._u))

    @property
    def u(self) -> np.ndarray:
        """The last good control."""
        return np.array([self._u[i] for i in range(self.files.law.n_inputs)])

    @property
    def log(self) -> np.ndarray:
        """The signals logged at the last good sample."""
        return np.array(list(self.state.log))

    def flat_state(self) -> np.ndarray:
        """The state's values (without the log), in the controller's `state_names` order."""
        return np.array([self._flat[i] for i in range(len(self.files.law.state_names))])


def load_c_controller(files: CFiles, folder: Path | None = None) -> CController:
    """Compile `files` with the host compiler (no warnings allowed) and load them."""
    target = Path(tempfile.mkdtemp(prefix="fotsm-sil-")) if folder is None else folder
    return CController(files, build_shared(files, target))


@dataclass(frozen=True)
class Agreement:
    """How the C code's outputs agree with `step()`'s, sample by sample."""

    precision: str
    samples: int
    bit_identical: int
    max_relative: float
    sign_flips: int
    status_mismatches: int
    failed_samples: int

    @property
    def identical(self) -> bool:
        """Every good sample bit-identical (u and state), every status the same."""
        return self.bit_identical == self.samples - self.failed_samples and self.status_mismatches == 0

    def as_dict(self) -> dict[str, Any]:
        return {
            "precision": self.precision,
            "samples": self.samples,
            "bit_identical": self.bit_identical,
            "max_relative_difference": self.max_relative,
            "sign_flips": self.sign_flips,
            "status_mismatches": self.status_mismatches,
            "non_ok_samples": self.failed_samples,
        }


def python_status(error: FotsmError) -> int | None:
    """The law status behind an error `step()` raised (None for an error of another kind)."""
    return error.status if isinstance(error, SimulationError) else None


def compare(
    controller: SampledController, c: CController, samples: Iterator[tuple[float, np.ndarray]], state: np.ndarray | None = None
) -> Agreement:
    """Feed both the same samples, from `state` (the controller's own by default); count
    the samples where u and the whole state are bit-identical."""
    state = controller.state if state is None else state.copy()
    total = identical = flips = mismatches = failed = 0
    worst = 0.0
    s_slots = [i for i, name in enumerate(controller.log_names) if name.startswith("s")]
    for t, x in samples:
        total += 1
        status = c.step(t, x)
        try:
            sample = controller.evaluate(t, x, state)
        except FotsmError as error:
            mismatches += status != python_status(error)
            failed += 1
            continue
        if status != Status.OK:
            mismatches += 1
            continue
        state = sample.state
        ours, theirs = c.u, sample.u
        if np.array_equal(ours, theirs) and np.array_equal(c.flat_state(), state):
            identical += 1
        scale = np.maximum(np.abs(theirs), np.finfo(np.float64).tiny)
        worst = max(worst, float(np.max(np.abs(ours - theirs) / scale)))
        flips += int(np.any(np.sign(c.log[s_slots]) != np.sign(sample.log[s_slots])))
    return Agreement(c.files.precision.name, total, identical, worst, flips, mismatches, failed)


def frozen_twin(controller: SampledController) -> SampledController:
    """The controller with weights that cannot move (gamma = `FROZEN_GAMMA`: a step of
    Ts s phi / gamma is lost in the rounding of any weight that is not exactly 0), the Python
    reference of code exported with frozen weights."""
    return controller.replace(gamma=FROZEN_GAMMA)


FROZEN_GAMMA = 1e300


def engine_run(experiment: Experiment) -> SimulationResult:
    """`simulate(experiment)`, or the part it ran when the run stopped (diverged)."""
    try:
        return simulate(experiment)
    except SimulationError as stopped:
        return stopped.result  # type: ignore[attr-defined]


def trajectory_samples(experiment: Experiment) -> Iterator[tuple[float, np.ndarray]]:
    """The measurements the law read in a `simulate()` run of `experiment` (as far as it ran),
    sample by sample: the states through the experiment's sensor (the states themselves with
    the ideal one), from the first measurement that arrived."""
    result = engine_run(experiment)
    sensor = Sensor(experiment.sensor, result.x.shape[1])
    for k in range(result.t.size - 1):
        measured = sensor.measure(result.x[k])
        if measured is not None:
            yield float(result.t[k]), measured.copy()


def random_excursions(
    n_states: int, scale: float, seed: int = 1, count: int = EXCURSIONS, Ts: float = 1e-3
) -> Iterator[tuple[float, np.ndarray]]:
    """Random states around the origin (`scale` wide, with jumps), one NaN or infinity every
    `NONFINITE_EVERY` samples, at increasing sample times."""
    generator = np.random.default_rng(seed)
    t = 0.0
    for k in range(count):
        t += Ts * float(generator.uniform(0.5, 1.5))
        x = generator.normal(0.0, scale, n_states) * (10.0 if k % 13 == 0 else 1.0)
        if k % NONFINITE_EVERY == NONFINITE_EVERY - 1:
            x[k % n_states] = math.nan if k % 2 else math.inf
        yield t, x


@dataclass(frozen=True)
class LoopOutcome:
    """A closed-loop run of the C controller beside the engine's run of the same experiment:
    the residual band (max |x| over the last 20%; of the angle errors q_i - q_d,i for a
    joint-space controller, as `fotsm.metrics.tracking` measures them) and t_conv at 1e-3 of
    each, and how far the states went apart."""

    band: float
    t_conv: float
    engine_band: float
    engine_t_conv: float
    max_state_difference: float
    stopped: int

    def as_dict(self) -> dict[str, Any]:
        return {
            "band": self.band,
            "t_conv_1e-3": self.t_conv,
            "engine_band": self.engine_band,
            "engine_t_conv_1e-3": self.engine_t_conv,
            "max_state_difference": self.max_state_difference,
            "stopped_at_sample": self.stopped,
        }


def c_law_parts(controller: SampledController, c: CController) -> LawParts:
    """The C controller in the law slot of the engine's loop: a law (`LAW_SIGNATURE`) that
    calls `NAME_step` on the measurement and copies its u and logs; its state lives in the C
    struct (`NAME_reset` starts it where the design starts)."""
    log_size = len(controller.log_names)

    def c_law(t, z, params, state, work, u, log):  # type: ignore[no-untyped-def]
        status = c.step(t, z)
        if status == Status.OK:
            u[:] = c.u
            log[:] = c.log[:log_size]
        return status

    empty = np.zeros(0)
    return LawParts(c_law, empty, empty, 0, controller.log_names, controller.n_inputs, None, empty, 0)


def closed_loop(experiment: Experiment, c: CController) -> LoopOutcome:
    """The C controller in the engine's own loop (its `PreparedRun`, the loop interpreted
    with the C law in the law slot: the experiment's sensor and actuator, u held over each
    sample, the plant advanced by its own sample integrator), beside `simulate()`; both start
    from the design's initial state (`NAME_reset`), over the samples the engine's run reached.
    `stopped` is the sample where the C loop stopped before that (a refusal, a diverging
    state), -1 if it did not."""
    reference = engine_run(experiment)
    c.reset()
    prepared = PreparedRun(experiment, engine="python", parts=c_law_parts(experiment.controller, c))
    status, k = prepared.execute()
    stopped = k if status != Status.OK and k < reference.t.size - 1 else -1
    ours = prepared.result().truncated(min(k + 1, reference.t.size))
    difference = float(np.max(np.abs(ours.x - reference.x[: ours.t.size])))
    controller = experiment.controller
    if isinstance(controller, TrackingController):
        ours, reference = angle_error_result(ours, controller.reference), angle_error_result(reference, controller.reference)
    return LoopOutcome(
        residual_band(ours.t, ours.x),
        convergence_time(ours.t, ours.x, 1e-3),
        residual_band(reference.t, reference.x),
        convergence_time(reference.t, reference.x, 1e-3),
        difference,
        stopped,
    )


@dataclass(frozen=True)
class Verification:
    """The SIL results of one export: open loop on a `simulate()` run's measurements (when
    there is an experiment) and on random excursions, and the closed loop."""

    trajectory: Agreement | None
    excursions: Agreement
    loop: LoopOutcome | None

    @property
    def passed(self) -> bool:
        """Double precision: every good sample bit-identical or within `RELATIVE_TOLERANCE`,
        no flipped sign of s, every status the same. Single precision: the statuses agree and
        the closed loop ran to the end."""
        agreements = [a for a in (self.trajectory, self.excursions) if a is not None]
        if any(a.status_mismatches for a in agreements):
            return False
        if agreements[0].precision == "double":
            return all(a.max_relative <= RELATIVE_TOLERANCE and a.sign_flips == 0 for a in agreements)
        return self.loop is None or self.loop.stopped < 0

    def as_dict(self) -> dict[str, Any]:
        return {
            "passed": self.passed,
            "trajectory": None if self.trajectory is None else self.trajectory.as_dict(),
            "excursions": self.excursions.as_dict(),
            "closed_loop": None if self.loop is None else self.loop.as_dict(),
        }


RELATIVE_TOLERANCE = 1e-12


def verify_export(
    controller: SampledController, files: CFiles, experiment: Experiment | None = None, frozen: bool = False
) -> Verification:
    """Compile `files` on the host and check them against `controller` (see the module doc);
    the experiment, when given, supplies the measurements and the closed loop."""
    reference = frozen_twin(controller) if frozen and files.law.weights else controller
    state = controller.state
    trajectory = (
        None if experiment is None else compare(reference, load_c_controller(files), trajectory_samples(experiment), state)
    )
    scale = 1.0 if experiment is None else max(1.0, float(np.max(np.abs(experiment.x0))))
    excursions = compare(
        reference, load_c_controller(files), random_excursions(controller.n_states, scale, Ts=controller.Ts), state
    )
    loop = None if experiment is None or frozen else closed_loop(experiment, load_c_controller(files))
    return Verification(trajectory, excursions, loop)

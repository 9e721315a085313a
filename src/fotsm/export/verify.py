"""Software in the loop: the emitted C against the controller's own `step()`.

- Open loop: the C library (host compiler, called through cffi) and `step()` (by way of
  `evaluate`, the same compiled law from a given state) are fed the same samples, the
  measurements of a `simulate()` run and random excursions (with non-finite ones among them),
  and their u, status and s are compared sample by sample. In double precision each u should
  be bit-identical; a sample where s has another sign is counted apart (a flipped switching
  sign is a fault to explain, never a tolerance). In single precision every sample is held
  to the criterion of `fotsm.export.rounding`: the law in double on the C's own inputs, from
  the C's state, within an allowance derived from float's rounding.
- Closed loop: the C controller in the law slot of the engine's own loop
  (`fotsm.simulation.loop`, interpreted: the experiment's plant, sensor and actuator, the
  same kernels); its band and convergence time against the engine's run. In double precision
  its states must be the engine's to the last bit; in single precision (the C keeps a float
  state, so its trajectory drifts, as a sliding mode's is not bit-stable) it must run to the
  end.

`Verification.failures` says, in words, what did not hold; a check of no sample at all is a
failure too (it checked nothing).
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fotsm._io import finite_or_none
from fotsm.controllers.base import LawParts, SampledController
from fotsm.controllers.joint.tracking import TrackingController
from fotsm.errors import FotsmError, SimulationError
from fotsm.export.files import CFiles, frozen_twin
from fotsm.export.rounding import RoundingAgreement, compare_rounded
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
    def checked(self) -> int:
        """The samples both accepted, whose outputs were compared."""
        return self.samples - self.failed_samples - self.status_mismatches

    @property
    def identical(self) -> bool:
        """Every good sample bit-identical (u and state), every status the same."""
        return self.bit_identical == self.samples - self.failed_samples and self.status_mismatches == 0

    @property
    def passed(self) -> bool:
        """Some sample checked, every good one within `RELATIVE_TOLERANCE` (bit-identical in
        practice), no flipped sign of s, every status the same."""
        return (
            self.checked > 0 and self.status_mismatches == 0 and self.sign_flips == 0 and self.max_relative <= RELATIVE_TOLERANCE
        )

    def as_dict(self) -> dict[str, Any]:
        return {
            "precision": self.precision,
            "criterion": f"bit-identical (relative difference <= {RELATIVE_TOLERANCE:g}), no flipped sign of s",
            "samples": self.samples,
            "checked": self.checked,
            "bit_identical": self.bit_identical,
            "max_relative_difference": self.max_relative,
            "sign_flips": self.sign_flips,
            "status_mismatches": self.status_mismatches,
            "non_ok_samples": self.failed_samples,
        }


def python_status(error: FotsmError) -> int | None:
    """The law status behind an error `step()` raised (None for an error of another kind)."""
    return error.status if isinstance(error, SimulationError) else None


@dataclass
class Recording:
    """What a controller answered at each sample of a run: the status (None where Python
    raised an error of another kind than a law status), u, the state in `state_names` order and
    the logged signals, as they stood after the sample (unchanged after a refused one)."""

    status: list[int | None] = field(default_factory=list)
    u: list[np.ndarray] = field(default_factory=list)
    state: list[np.ndarray] = field(default_factory=list)
    log: list[np.ndarray] = field(default_factory=list)

    def add(self, status: int | None, u: np.ndarray, state: np.ndarray, log: np.ndarray) -> None:
        """Append one sample's answer (copies of the arrays)."""
        self.status.append(status)
        self.u.append(np.array(u, dtype=np.float64))
        self.state.append(np.array(state, dtype=np.float64))
        self.log.append(np.array(log, dtype=np.float64))


def record(c: CController, samples: Iterable[tuple[float, np.ndarray]]) -> Recording:
    """The answers of the C controller `c` (or any object with its interface) to `samples`."""
    recording = Recording()
    for t, x in samples:
        recording.add(c.step(t, x), c.u, c.flat_state(), c.log)
    return recording


def record_python(
    controller: SampledController, samples: Iterable[tuple[float, np.ndarray]], state: np.ndarray | None = None
) -> Recording:
    """The answers of `step()` (by way of `evaluate`) to `samples`, from `state` (the
    controller's own by default); a refused sample leaves u and the state as they were."""
    state = controller.state if state is None else state.copy()
    u, log = np.zeros(controller.n_inputs), np.full(len(controller.log_names), np.nan)
    recording = Recording()
    for t, x in samples:
        try:
            u, state, log = controller.evaluate(t, x, state)
            status: int | None = Status.OK
        except FotsmError as error:
            status = python_status(error)
        recording.add(status, u, state, log)
    return recording


def agreement(ours: Recording, reference: Recording, log_names: tuple[str, ...], precision: str) -> Agreement:
    """Count, sample by sample, where `ours` has the status of `reference` and, on the good
    samples, the bit-identical u and state; the largest relative difference of u and the
    samples where a sliding variable (a log signal named s...) has another sign."""
    identical = flips = mismatches = failed = 0
    worst = 0.0
    s_slots = [i for i, name in enumerate(log_names) if name.startswith("s")]
    for k, theirs_status in enumerate(reference.status):
        if theirs_status != Status.OK:
            mismatches += ours.status[k] != theirs_status
            failed += 1
            continue
        if ours.status[k] != Status.OK:
            mismatches += 1
            continue
        mine, theirs = ours.u[k], reference.u[k]
        if np.array_equal(mine, theirs) and np.array_equal(ours.state[k], reference.state[k]):
            identical += 1
        scale = np.maximum(np.abs(theirs), np.finfo(np.float64).tiny)
        worst = max(worst, float(np.max(np.abs(mine - theirs) / scale)))
        flips += int(np.any(np.sign(ours.log[k][s_slots]) != np.sign(reference.log[k][s_slots])))
    return Agreement(precision, len(reference.status), identical, worst, flips, mismatches, failed)


def compare(
    controller: SampledController, c: CController, samples: Iterable[tuple[float, np.ndarray]], state: np.ndarray | None = None
) -> Agreement:
    """Feed both the same samples, from `state` (the controller's own by default); count
    the samples where u and the whole state are bit-identical."""
    fed = list(samples)
    reference = record_python(controller, fed, state)
    return agreement(record(c, fed), reference, controller.log_names, c.files.precision.name)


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
        """Plain values; a t_conv that was not reached is null."""
        return {
            "band": finite_or_none(self.band),
            "t_conv_1e-3": finite_or_none(self.t_conv),
            "engine_band": finite_or_none(self.engine_band),
            "engine_t_conv_1e-3": finite_or_none(self.engine_t_conv),
            "max_state_difference": finite_or_none(self.max_state_difference),
            "stopped_at_sample": self.stopped,
        }


def c_law_parts(parts: LawParts, c: CController, last: float) -> LawParts:
    """The C controller in the law slot of the engine's loop, for the controller of law parts
    `parts`: a law (`LAW_SIGNATURE`) that calls `NAME_step` on the measurement and copies its u
    and logs; its state lives in the C struct (`NAME_reset` starts it where the design starts).
    At the `last` sample time, whose control no step of the plant uses (the engine computes it
    for its logs), the C is not stepped: it runs once per step of the plant."""
    log_size = len(parts.log_names)

    def c_law(t, z, params, state, work, u, log):  # type: ignore[no-untyped-def]
        if t == last:
            return Status.OK
        status = c.step(t, z)
        if status == Status.OK:
            u[:] = c.u
            log[:] = c.log[:log_size]
        return status

    empty = np.zeros(0)
    return LawParts(c_law, empty, empty, 0, parts.log_names, parts.n_inputs, None, empty, 0)


def closed_loop(experiment: Experiment, c: CController) -> LoopOutcome:
    """The C controller in the engine's own loop (its `PreparedRun`, the loop interpreted
    with the C law in the law slot: the experiment's sensor and actuator, u held over each
    sample, the plant advanced by its own sample integrator), beside `simulate()`; both start
    from the design's initial state (`NAME_reset`), over the samples the engine's run reached.
    `stopped` is the sample where the C loop stopped before that (a refusal, a diverging
    state), -1 if it did not."""
    reference = engine_run(experiment)
    c.reset()
    last = experiment.t0 + (experiment.n_samples() - 1) * experiment.Ts  # the loop's time of its last sample
    prepared = PreparedRun(experiment, engine="python", parts=c_law_parts(experiment.controller.law_parts(), c, last))
    status, k = prepared.execute()
    stopped = k if status != Status.OK and k < reference.t.size - 1 else -1
    ours = prepared.result().truncated(min(k + 1, reference.t.size))
    difference = float(np.max(np.abs(ours.x - reference.x[: ours.t.size])))
    return LoopOutcome(
        *loop_metrics(ours, experiment.controller), *loop_metrics(reference, experiment.controller), difference, stopped
    )


def loop_metrics(result: SimulationResult, controller: object) -> tuple[float, float]:
    """The band (max |x| over the last 20%) and t_conv at 1e-3 of a run, of the angle errors
    q_i - q_d,i for a joint-space controller."""
    if isinstance(controller, TrackingController):
        result = angle_error_result(result, controller.reference)
    return residual_band(result.t, result.x), convergence_time(result.t, result.x, 1e-3)


@dataclass(frozen=True)
class Verification:
    """The SIL results of one export: open loop on a `simulate()` run's measurements (when
    there is an experiment) and on random excursions, and the closed loop."""

    trajectory: Agreement | RoundingAgreement | None
    excursions: Agreement | RoundingAgreement
    loop: LoopOutcome | None

    @property
    def precision(self) -> str:
        """The arithmetic of the C checked: "double" or "single"."""
        return self.excursions.precision

    @property
    def failures(self) -> list[str]:
        """What did not hold, in words (nothing: the verification passed). Double precision:
        every good sample bit-identical (within `RELATIVE_TOLERANCE`), no flipped sign of s,
        every status the same, the closed loop the engine's run to the last bit. Single
        precision: every sample within the rounding criterion (`fotsm.export.rounding`), every
        status the same, the closed loop run to the end. A run of no sample checks nothing."""
        found = []
        for name, agreement in (("trajectory", self.trajectory), ("excursions", self.excursions)):
            if agreement is not None:
                found += [f"{name}: {text}" for text in agreement_failures(agreement)]
        if self.loop is not None:
            if self.loop.stopped >= 0:
                found.append(f"closed loop: the C refused sample {self.loop.stopped}, where the engine's run went on")
            elif self.precision == "double" and self.loop.max_state_difference != 0.0:
                found.append(f"closed loop: the states left the engine's run, by up to {self.loop.max_state_difference:.3g}")
        return found

    @property
    def passed(self) -> bool:
        """Whether every check held (`failures` is empty)."""
        return not self.failures

    def as_dict(self) -> dict[str, Any]:
        return {
            "passed": self.passed,
            "failures": self.failures,
            "trajectory": None if self.trajectory is None else self.trajectory.as_dict(),
            "excursions": self.excursions.as_dict(),
            "closed_loop": None if self.loop is None else self.loop.as_dict(),
        }


def agreement_failures(agreement: Agreement | RoundingAgreement) -> list[str]:
    """What an open-loop comparison did not meet, in words."""
    if agreement.checked == 0:
        return [f"checked nothing: of {agreement.samples} samples none was accepted by both C and Python"]
    found = []
    if agreement.status_mismatches:
        found.append(f"{agreement.status_mismatches} samples with another status in C than in Python")
    if isinstance(agreement, RoundingAgreement):
        if agreement.beyond:
            found.append(
                f"{agreement.beyond} of {agreement.checked} samples beyond the rounding allowance; the worst, {agreement.worst}"
            )
        return found
    if agreement.sign_flips:
        found.append(f"{agreement.sign_flips} samples where s has another sign")
    if agreement.max_relative > RELATIVE_TOLERANCE:
        found.append(f"u apart by up to {agreement.max_relative:.3g} relative, above {RELATIVE_TOLERANCE:g}")
    return found


RELATIVE_TOLERANCE = 1e-12


def verify_export(
    controller: SampledController, files: CFiles, experiment: Experiment | None = None, frozen: bool = False
) -> Verification:
    """Compile `files` on the host and check them against `controller` (see the module doc);
    the experiment, when given, supplies the measurements and the closed loop."""
    reference = frozen_twin(controller) if frozen else controller
    state = controller.state

    def checked(samples: Iterator[tuple[float, np.ndarray]]) -> Agreement | RoundingAgreement:
        c = load_c_controller(files)
        if files.precision.name == "single":
            return compare_rounded(reference, c, samples)
        return compare(reference, c, samples, state)

    trajectory = None if experiment is None else checked(trajectory_samples(experiment))
    scale = 1.0 if experiment is None else max(1.0, float(np.max(np.abs(experiment.x0))))
    excursions = checked(random_excursions(controller.n_states, scale, Ts=controller.Ts))
    loop = None if experiment is None or frozen else closed_loop(experiment, load_c_controller(files))
    return Verification(trajectory, excursions, loop)

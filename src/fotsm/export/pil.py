"""Processor in the loop: the exported controller on an emulated Cortex-M4F, in closed loop
with the plant simulated on the host.

- The firmware: the controller's C built for a Cortex-M4F (`arm-none-eabi-gcc`, hard float
  fpv4-sp-d16, newlib, semihosting) with the files of `fotsm/export/target/`: the vector table
  and reset handler (`startup.c`), the AN386 memory map (`an386.ld`) and the sample loop
  (`pil_main.c`).
- The run: `qemu-system-arm -M mps2-an386`; every sample the host writes the measurement to the
  FIFO `pil.in`, the target answers with its status, u, its whole state, its log and the stack
  the step used on `pil.out` (semihosting file I/O), and the host advances the plant by the
  experiment's sensor, actuator and sample integrator (`verify.closed_loop`, the SIL loop).
- The cost: the instructions of each step, counted by the TCG plugin built from
  `target/insn_count.c`; the sections of the controller and of the whole firmware
  (`arm-none-eabi-size`); the stack, from `-fstack-usage` (the controller's own frames) and
  measured on the target (the stack painted before each step, libm included).
- The comparison: the target's answers against the host's to the same measurements, sample by
  sample: Python's `step()` and the same C built for the host (`verify.agreement`).
"""

from __future__ import annotations

import contextlib
import math
import os
import select
import shutil
import subprocess
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fotsm.controllers.base import SampledController
from fotsm.errors import ConfigurationError
from fotsm.export.files import CFiles, exported_design
from fotsm.export.toolchains import (
    CORTEX_M4,
    STRICT_FLOATS,
    Sizes,
    host_compiler,
    object_sizes,
    run,
    tool,
    warning_flags,
    write_sources,
)
from fotsm.export.verify import (
    Agreement,
    LoopOutcome,
    Recording,
    agreement,
    closed_loop,
    load_c_controller,
    record,
    record_python,
)
from fotsm.simulation.experiment import Experiment

#: The folder of the firmware's sources and of the instruction counter.
TARGET_FILES = Path(__file__).with_name("target")
QEMU = ("-M", "mps2-an386", "-nographic", "-monitor", "none", "-serial", "none", "-semihosting-config", "enable=on,target=native")
#: How long the host waits for one answer of the target before it gives up (s).
ANSWER_TIMEOUT = 60.0
#: The stack below the step that the firmware paints (pil_main.c PAINTED_WORDS).
PAINTED_BYTES = 4096 * 4
#: Commands of a frame (pil_main.c).
STEP, RESET, INIT = 0.0, 1.0, 2.0


@dataclass(frozen=True)
class Firmware:
    """A PIL firmware image: the ELF, the sections of the controller object (NAME.o) and of
    the whole image (newlib's stdio and libm included), the stack frames of the controller's
    functions (`-fstack-usage`, bytes) and the addresses of the instruction counter's markers."""

    elf: Path
    controller: Sizes
    image: Sizes
    frames: dict[str, int]
    begin: int
    end: int


def build_firmware(files: CFiles, folder: Path) -> Firmware:
    """Compile the controller (every warning an error) and the firmware for a Cortex-M4F and
    link them for the MPS2 AN386 board."""
    compiler = tool("arm-none-eabi-gcc")
    source = write_sources(files, folder)
    main = folder / "pil_main.c"
    main.write_text(
        files.render((TARGET_FILES / "pil_main.c").read_text(encoding="utf-8")),
        encoding="utf-8",
    )
    for name in ("startup.c", "an386.ld"):
        shutil.copyfile(TARGET_FILES / name, folder / name)
    flags = (*warning_flags(files), *STRICT_FLOATS, *CORTEX_M4)
    controller = folder / f"{files.name}.o"
    run([compiler, *flags, "-fstack-usage", "-c", str(source), "-o", str(controller)], f"the Cortex-M4 build of {source.name}")
    objects = [controller]
    for unit in (main, folder / "startup.c"):
        objects.append(unit.with_suffix(".o"))
        run([compiler, *flags, "-c", str(unit), "-o", str(objects[-1])], f"the Cortex-M4 build of {unit.name}")
    elf = folder / f"{files.name}-pil.elf"
    link = ("-nostartfiles", "-T", str(folder / "an386.ld"), "--specs=rdimon.specs")
    run([compiler, *CORTEX_M4, *link, *map(str, objects), "-o", str(elf), "-lm"], "linking the PIL firmware")
    symbols = symbol_addresses(elf)
    return Firmware(elf, object_sizes(controller), image_sizes(elf), stack_frames(controller.with_suffix(".su")), *symbols)


def symbol_addresses(elf: Path) -> tuple[int, int]:
    """The addresses of pil_begin and pil_end in `elf` (arm-none-eabi-nm)."""
    table: dict[str, int] = {}
    for line in run([tool("arm-none-eabi-nm"), str(elf)], "arm-none-eabi-nm").splitlines():
        parts = line.split()
        if len(parts) == 3:
            table[parts[2]] = int(parts[0], 16)
    return table["pil_begin"], table["pil_end"]


def image_sizes(elf: Path) -> Sizes:
    """text (code, constants, unwind tables), data and bss of a linked image, without the
    heap and the stack that the linker script reserves (arm-none-eabi-size -A)."""
    sections: dict[str, int] = {}
    for line in run([tool("arm-none-eabi-size"), "-A", str(elf)], "arm-none-eabi-size").splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[1].isdigit():
            sections[parts[0]] = int(parts[1])
    return Sizes(sections.get(".text", 0) + sections.get(".ARM.exidx", 0), sections.get(".data", 0), sections.get(".bss", 0))


def stack_frames(path: Path) -> dict[str, int]:
    """function: frame bytes, from gcc's -fstack-usage file (lines `file:line:col:name bytes kind`)."""
    frames: dict[str, int] = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        where, size, _ = line.split("\t")
        frames[where.rsplit(":", 1)[-1]] = int(size)
    return frames


def build_counter(folder: Path) -> Path:
    """The instruction-counting TCG plugin, a shared library built by the host compiler."""
    library = folder / "libinsn_count.so"
    flags = ("-std=c11", "-O2", "-shared", "-fPIC", "-fvisibility=hidden", "-Wall", "-Wextra", "-Werror")
    run([host_compiler(), *flags, str(TARGET_FILES / "insn_count.c"), "-o", str(library)], "building the instruction counter")
    return library


class EmulatedController:
    """The firmware running under qemu-system-arm, with the interface of the host's
    `verify.CController` (`reset`, `step(t, x) -> status`, `u`, `log`, `flat_state()`), so that
    the SIL closed loop drives it. Every step's answer is kept in `recording`, its measurement in
    `samples` and the stack it used in `stack` (bytes)."""

    def __init__(
        self,
        files: CFiles,
        firmware: Firmware,
        folder: Path,
        counter: Path | None = None,
        on_sample: Callable[[], None] | None = None,
    ) -> None:
        self.files = files
        self._on_sample = on_sample
        folder = folder.resolve()
        law = files.law
        self._sizes = (law.n_inputs, len(law.state_names), len(law.log_names))
        self._answer_bytes = 8 * (2 + sum(self._sizes))
        self.recording = Recording()
        self.samples: list[tuple[float, np.ndarray]] = []
        self.stack: list[int] = []
        self._answer = np.zeros(2 + sum(self._sizes))
        self.counts_file = folder.resolve() / "insn_counts.bin"
        with contextlib.suppress(FileNotFoundError):
            self.counts_file.unlink()  # this run's counts only
        self._fifos = (folder / "pil.in", folder / "pil.out")
        for fifo in self._fifos:
            with contextlib.suppress(FileNotFoundError):
                fifo.unlink()
            os.mkfifo(fifo)
        command = [tool("qemu-system-arm"), *QEMU, "-kernel", str(firmware.elf.resolve())]
        if counter is not None:
            command += ["-plugin", f"{counter.resolve()},begin={firmware.begin:#x},end={firmware.end:#x},out={self.counts_file}"]
        self._log_path = folder / "qemu.log"
        with open(self._log_path, "wb") as log:
            self._process = subprocess.Popen(command, cwd=folder, stdin=subprocess.DEVNULL, stdout=log, stderr=log)
        self._to_target = os.open(folder / "pil.in", os.O_RDWR)  # opening for reading and writing never blocks
        self._from_target = os.open(folder / "pil.out", os.O_RDONLY | os.O_NONBLOCK)
        self._open = [self._to_target, self._from_target]

    def _exchange(self, command: float, t: float, x: np.ndarray) -> np.ndarray:
        frame = np.empty(2 + self.files.law.n_states)
        frame[0], frame[1], frame[2:] = command, t, x
        os.write(self._to_target, frame.astype("<f8").tobytes())
        received = b""
        deadline = time.monotonic() + ANSWER_TIMEOUT
        while len(received) < self._answer_bytes:
            try:
                chunk = os.read(self._from_target, self._answer_bytes - len(received))
            except BlockingIOError:
                chunk = None
                select.select([self._from_target], [], [], 0.5)
            if chunk == b"":  # no writer yet (the target has not opened pil.out) or no more
                self._check_alive()
                time.sleep(1e-4)
            elif chunk:
                received += chunk
            if time.monotonic() > deadline:
                raise ConfigurationError(f"the PIL target gave no answer within {ANSWER_TIMEOUT:g} s")
        self._answer = np.frombuffer(received, dtype="<f8").copy()
        return self._answer

    def _check_alive(self) -> None:
        code = self._process.poll()
        if code is not None:
            raise ConfigurationError(f"the PIL target stopped with exit code {code}: {self._qemu_output()}")

    def _qemu_output(self) -> str:
        text = self._log_path.read_text(encoding="utf-8", errors="replace").strip()
        return " | ".join(text.splitlines()[:3]) or "no output"

    def reset(self) -> None:
        """NAME_reset on the target."""
        self._exchange(RESET, 0.0, np.zeros(self.files.law.n_states))

    def step(self, t: float, x: np.ndarray) -> int:
        """NAME_step on the target at (t, x); the status."""
        measured = np.array(x, dtype=np.float64)
        answer = self._exchange(STEP, t, measured)
        if self._on_sample is not None:
            self._on_sample()
        status = int(answer[0])
        self.samples.append((float(t), measured))
        self.stack.append(int(answer[1]))
        self.recording.add(status, self.u, self.flat_state(), self.log)
        return status

    @property
    def u(self) -> np.ndarray:
        """The last good control."""
        return self._answer[2 : 2 + self._sizes[0]].copy()

    def flat_state(self) -> np.ndarray:
        """The state's values in `state_names` order."""
        start = 2 + self._sizes[0]
        return self._answer[start : start + self._sizes[1]].copy()

    @property
    def log(self) -> np.ndarray:
        """The signals logged at the last good sample."""
        return self._answer[2 + self._sizes[0] + self._sizes[1] :].copy()

    def finish(self) -> np.ndarray:
        """End the firmware (pil.in closed) and return the instructions of each step (the
        counter's markers' own cost, the first window of the firmware, taken off)."""
        self._close(self._to_target)
        try:
            code = self._process.wait(timeout=ANSWER_TIMEOUT)
        finally:
            self._close(self._from_target)
        if code != 0:
            raise ConfigurationError(f"the PIL target stopped with exit code {code}: {self._qemu_output()}")
        if not self.counts_file.exists():
            return np.zeros(0, dtype=np.int64)
        windows = np.fromfile(self.counts_file, dtype="<u8").astype(np.int64)
        return windows[1:] - windows[0] if windows.size else windows

    def _close(self, descriptor: int) -> None:
        if descriptor in self._open:
            self._open.remove(descriptor)
            os.close(descriptor)

    def kill(self) -> None:
        """Stop the emulator (after an error), close the FIFOs and remove them: only this run uses them."""
        for descriptor in list(self._open):
            self._close(descriptor)
        if self._process.poll() is None:
            self._process.kill()
            self._process.wait()
        for fifo in self._fifos:
            with contextlib.suppress(FileNotFoundError):
                fifo.unlink()


@contextlib.contextmanager
def emulated(
    files: CFiles,
    firmware: Firmware,
    folder: Path,
    counter: Path | None = None,
    on_sample: Callable[[], None] | None = None,
) -> Iterator[EmulatedController]:
    """An `EmulatedController` that is stopped however the block ends."""
    target = EmulatedController(files, firmware, folder, counter, on_sample)
    try:
        yield target
    finally:
        target.kill()


@dataclass(frozen=True)
class Cost:
    """The price of one step on the Cortex-M4F: instructions per step (QEMU counts them
    exactly; it models no cycles), the sections, the stack."""

    instructions: np.ndarray
    controller: Sizes
    image: Sizes
    frames: dict[str, int]
    stack: np.ndarray

    def as_dict(self) -> dict[str, Any]:
        counts = self.instructions
        shown: dict[str, Any] = {
            "instructions_per_step": None
            if counts.size == 0
            else {
                "min": int(counts.min()),
                "median": float(np.median(counts)),
                "mean": float(counts.mean()),
                "max": int(counts.max()),
                "microseconds_at_168_MHz_one_per_cycle": float(counts.mean()) / 168.0,
            },
            "controller_object": vars(self.controller),
            "firmware_image": vars(self.image),
            "stack_frames_bytes": self.frames,
            "stack_measured_bytes": {
                "max": int(self.stack.max()) if self.stack.size else None,
                "at_least": bool(self.stack.size and self.stack.max() >= PAINTED_BYTES),
            },
        }
        return shown


def drive(
    experiment: Experiment, files: CFiles, folder: Path, on_sample: Callable[[], None] | None = None
) -> tuple[LoopOutcome, Recording, list[tuple[float, np.ndarray]], Cost]:
    """Build and run the firmware in closed loop with `experiment`'s plant; the loop's
    outcome against the engine's run, the target's recording and measurements, and the cost."""
    folder.mkdir(parents=True, exist_ok=True)
    firmware = build_firmware(files, folder)
    counter = build_counter(folder)
    with emulated(files, firmware, folder, counter, on_sample) as target:
        loop = closed_loop(experiment, target)  # type: ignore[arg-type]
        counts = target.finish()
    cost = Cost(counts, firmware.controller, firmware.image, firmware.frames, np.array(target.stack))
    return loop, target.recording, target.samples, cost


@dataclass(frozen=True)
class Tolerance:
    """What the PIL check allows between the target and the host (docs/c-export.md, "which
    libm"): newlib's elementary functions differ from glibc's by an ulp on some arguments, and
    the difference is carried by the law's integrators (the weights, the filter) from then on.

    Open loop, against the same C built for the host and fed the same measurements: every
    status the same, and |u_target - u_host| at most `u_share` of the run's largest |u|.
    Closed loop, against the same C's closed loop on the host (in double precision the
    engine's run to the last bit): stopped both or neither; t_conv within `t_conv_samples`
    samples (or not reached by both); the band within a factor `band_ratio` of the host's.

    The numbers rest on the perturbation analysis of `benchmarks/libm.py` (every elementary
    function's result moved by one ulp at the share of calls where newlib and glibc differ,
    Cases 1-4 and both arm laws, 10 s): u moved open loop by at most 1.22e-9 of its largest
    value in double and 2.67e-2 in single, t_conv by 0 samples in double and 3 in single, the
    band by a factor of up to 2.70 (the arm in double; moving x0 by one ulp moves it 1.98
    times). So u and t_conv are checked closely, with a margin, and the band only against
    gross disagreement: in the last bits it is not a stable quantity.
    """

    u_share: float
    t_conv_samples: int
    band_ratio: float

    def check(
        self, host: Agreement, u_shares: dict[str, float], loop: LoopOutcome, host_loop: LoopOutcome, Ts: float
    ) -> list[str]:
        """The failed conditions, as sentences (none when the target passes); `u_shares` are
        the largest differences of u from each reference ("host C", and "Python's step()" in
        double precision, where the host C is Python's to the last bit)."""
        failed = []
        if host.status_mismatches:
            failed.append(f"{host.status_mismatches} samples with another status than the host's")
        for reference, share in u_shares.items():
            if not share <= self.u_share:
                failed.append(f"u apart from {reference}'s by {share:.3g} of its largest value (allowed {self.u_share:g})")
        if (loop.stopped >= 0) != (host_loop.stopped >= 0):
            failed.append(f"the closed loop stopped at sample {loop.stopped}, the host's at {host_loop.stopped}")
        both_unreached = math.isinf(loop.t_conv) and math.isinf(host_loop.t_conv)
        if not (both_unreached or abs(loop.t_conv - host_loop.t_conv) <= (self.t_conv_samples + 1e-6) * Ts):
            failed.append(f"t_conv {loop.t_conv:.6g} s against the host's {host_loop.t_conv:.6g} s")
        if not host_loop.band / self.band_ratio <= loop.band <= host_loop.band * self.band_ratio:
            failed.append(f"band {loop.band:.4g} against the host's {host_loop.band:.4g}")
        return failed


TOLERANCES = {
    "double": Tolerance(u_share=1e-8, t_conv_samples=1, band_ratio=4.0),
    "single": Tolerance(u_share=0.1, t_conv_samples=10, band_ratio=4.0),
}


@dataclass(frozen=True)
class PilReport:
    """A PIL run: the target's answers against Python's `step()` and against the same C on the
    host, fed the measurements the target read; the target's closed loop and the host C's
    against the engine's run; the cost on the target; the tolerance's verdict."""

    precision: str
    python: Agreement
    host: Agreement
    u_share: float
    python_u_share: float
    same_u: int
    state_difference: float
    loop: LoopOutcome
    host_loop: LoopOutcome
    cost: Cost
    failures: tuple[str, ...]
    #: whether the weights were frozen (adaptation rate 0, `--frozen`) on the target and in the reference
    frozen: bool = False

    @property
    def passed(self) -> bool:
        return not self.failures

    def as_dict(self) -> dict[str, Any]:
        return {
            "passed": self.passed,
            "failures": list(self.failures),
            "precision": self.precision,
            "frozen": self.frozen,
            "against_python": {**self.python.as_dict(), "max_u_difference_share": self.python_u_share},
            "against_host_c": {
                **self.host.as_dict(),
                "u_bit_identical": self.same_u,
                "max_u_difference_share": self.u_share,
                "max_state_difference": self.state_difference,
            },
            "closed_loop": self.loop.as_dict(),
            "host_c_closed_loop": self.host_loop.as_dict(),
            "cost": self.cost.as_dict(),
        }


def largest_share(ours: Recording, reference: Recording, field: str) -> float:
    """max |ours - reference| of `field` (u or state) over the good samples of both, relative
    to the reference's largest magnitude (or absolute where that is below 1, for the state)."""
    good = [k for k, status in enumerate(reference.status) if status == 0 and ours.status[k] == 0]
    if not good:
        return 0.0
    mine = np.array([getattr(ours, field)[k] for k in good])
    theirs = np.array([getattr(reference, field)[k] for k in good])
    scale = float(np.max(np.abs(theirs))) if theirs.size else 0.0
    difference = float(np.max(np.abs(mine - theirs))) if theirs.size else 0.0
    return difference / max(scale, 1.0 if field == "state" else np.finfo(np.float64).tiny)


def run_pil(experiment: Experiment, files: CFiles, folder: Path, on_sample: Callable[[], None] | None = None) -> PilReport:
    """The PIL check of `files` (the C of `experiment.controller`) on `experiment`. Frozen
    files (`c_files(..., frozen=True)`) are held to the controller with its adaptation rates 0
    (`frozen_twin`), in the comparisons and in the engine's run."""
    controller = experiment.controller
    if not isinstance(controller, SampledController):
        raise ConfigurationError(f"PIL takes fotsm's own controllers; got {type(controller).__name__}")
    frozen = bool(files.law.adaptation)
    controller = exported_design(files, controller)
    experiment = experiment.replace(controller=controller)
    loop, target, samples, cost = drive(experiment, files, folder, on_sample)
    python = record_python(controller, samples, controller.law_parts().initial_state)
    host_c = load_c_controller(files, folder / "host")
    host_c.reset()
    host = record(host_c, samples)
    precision = files.precision.name
    names = controller.log_names
    u_share = largest_share(target, host, "u")
    host_loop = closed_loop(experiment, load_c_controller(files, folder / "host"))
    against_host = agreement(target, host, names, precision)
    python_u_share = largest_share(target, python, "u")
    shares = {"the host C": u_share}
    if precision == "double":
        shares["Python's step()"] = python_u_share
    failures = TOLERANCES[precision].check(against_host, shares, loop, host_loop, controller.Ts)
    return PilReport(
        precision,
        agreement(target, python, names, precision),
        against_host,
        u_share,
        python_u_share,
        sum(
            1
            for k, status in enumerate(host.status)
            if status == 0 == target.status[k] and np.array_equal(target.u[k], host.u[k])
        ),
        largest_share(target, host, "state"),
        loop,
        host_loop,
        cost,
        tuple(failures),
        frozen,
    )

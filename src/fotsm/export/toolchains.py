"""Compilers for the emitted C: the host's (a shared library for the SIL checks), the
Cortex-M4 cross compiler (the microcontroller build, with its sizes), and 32-bit ARM Linux
with qemu (an emulated run). Each is found on PATH; a missing one is a `ToolchainMissing`
that says which package provides it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fotsm.errors import ConfigurationError
from fotsm.export.files import CFiles

WARNINGS = ("-std=c99", "-Wall", "-Wextra", "-pedantic", "-Wconversion", "-Werror")
#: Floating-point contraction (fused multiply-add) off, as numba compiles fotsm's kernels.
STRICT_FLOATS = ("-ffp-contract=off",)
CORTEX_M4 = ("-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-O2")
PACKAGES = {
    "arm-none-eabi-gcc": "gcc-arm-none-eabi and libnewlib-arm-none-eabi",
    "arm-none-eabi-size": "binutils-arm-none-eabi (with gcc-arm-none-eabi)",
    "arm-none-eabi-nm": "binutils-arm-none-eabi (with gcc-arm-none-eabi)",
    "qemu-system-arm": "qemu-system-arm",
    "arm-linux-gnueabihf-gcc": "gcc-arm-linux-gnueabihf",
    "qemu-arm": "qemu-user",
}


class ToolchainMissing(ConfigurationError):
    """A compiler or emulator the task needs is not installed."""


@dataclass(frozen=True)
class Sizes:
    """Section sizes of an object file in bytes (arm-none-eabi-size)."""

    text: int
    data: int
    bss: int


def tool(name: str) -> str:
    """The path of the tool `name`, or `ToolchainMissing` naming its Debian package."""
    found = shutil.which(name)
    if found is None:
        raise ToolchainMissing(f"{name} is not installed (Debian package: {PACKAGES.get(name, name)})")
    return found


def host_compiler() -> str:
    """$CC, else gcc, cc or clang on PATH."""
    for name in (os.environ.get("CC"), "gcc", "cc", "clang"):
        if name and shutil.which(name):
            return str(shutil.which(name))
    raise ToolchainMissing("no C compiler found: install gcc or clang, or set CC")


def warning_flags(files: CFiles) -> tuple[str, ...]:
    """The warnings the emitted code must compile without (as errors)."""
    return (*WARNINGS, "-Wdouble-promotion") if files.precision.name == "single" else WARNINGS


def write_sources(files: CFiles, folder: Path) -> Path:
    """NAME.h and NAME.c in `folder`; the path of NAME.c."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{files.name}.h").write_text(files.header, encoding="utf-8")
    source = folder / f"{files.name}.c"
    source.write_text(files.source, encoding="utf-8")
    return source


def run(command: list[str], what: str) -> str:
    """Run `command`; its output, or a `ConfigurationError` with the compiler's first lines."""
    completed = subprocess.run(command, capture_output=True, text=True, check=False)
    if completed.returncode != 0 or completed.stderr.strip():
        first = " | ".join((completed.stderr or completed.stdout).strip().splitlines()[:3])
        raise ConfigurationError(f"{what} failed ({' '.join(Path(command[0]).name.split())}): {first}")
    return completed.stdout


def build_shared(files: CFiles, folder: Path, compiler: str | None = None) -> Path:
    """A shared library of the emitted code, built with no warnings allowed."""
    source = write_sources(files, folder)
    library = folder / f"lib{files.name}.so"
    cc = compiler or host_compiler()
    run(
        [cc, *warning_flags(files), *STRICT_FLOATS, "-O2", "-fPIC", "-shared", str(source), "-o", str(library), "-lm"],
        f"compiling {source.name}",
    )
    return library


def build_cortex_m4(files: CFiles, folder: Path) -> Sizes:
    """Compile for a Cortex-M4F (no warnings allowed) and return its sections' sizes."""
    source = write_sources(files, folder)
    target = folder / f"{files.name}.o"
    run(
        [tool("arm-none-eabi-gcc"), *warning_flags(files), *CORTEX_M4, "-c", str(source), "-o", str(target)],
        f"the Cortex-M4 build of {source.name}",
    )
    return object_sizes(target)


def object_sizes(path: Path) -> Sizes:
    """text, data, bss of an ARM object (Berkeley format of arm-none-eabi-size)."""
    lines = run([tool("arm-none-eabi-size"), str(path)], "arm-none-eabi-size").strip().splitlines()
    text, data, bss = (int(v) for v in lines[-1].split()[:3])
    return Sizes(text, data, bss)


#: A test driver (not part of the export): reads samples (t, x) as float64 from stdin, writes
#: each sample's status and u as float64 to stdout.
DRIVER = """#include <stdio.h>
#include "$name.h"

int main(void)
{
    $name_state state;
    double sample[1 + $upper_N_STATES];
    $name_real x[$upper_N_STATES];
    $name_real u[$upper_N_INPUTS] = {0};
    double row[1 + $upper_N_INPUTS];
    size_t i;
    $name_init(&state);
    while (fread(sample, sizeof(double), 1 + $upper_N_STATES, stdin) == 1 + $upper_N_STATES) {
        for (i = 0; i < $upper_N_STATES; ++i) {
            x[i] = ($name_real)sample[1 + i];
        }
        row[0] = (double)$name_step(&state, ($name_real)sample[0], x, u);
        for (i = 0; i < $upper_N_INPUTS; ++i) {
            row[1 + i] = (double)u[i];
        }
        fwrite(row, sizeof(double), 1 + $upper_N_INPUTS, stdout);
    }
    return 0;
}
"""


def build_driver(files: CFiles, folder: Path, compiler: str, flags: tuple[str, ...] = ()) -> Path:
    """The test driver linked with the emitted code by `compiler` (the host's or a cross one)."""
    source = write_sources(files, folder)
    driver = folder / "driver.c"
    driver.write_text(DRIVER.replace("$upper_", files.name.upper() + "_").replace("$name", files.name), encoding="utf-8")
    binary = folder / f"{files.name}-driver"
    run(
        [compiler, *warning_flags(files), *STRICT_FLOATS, "-O2", *flags, str(source), str(driver), "-o", str(binary), "-lm"],
        f"building the driver of {source.name}",
    )
    return binary


def run_driver(binary: Path, samples: np.ndarray, n_inputs: int, emulator: str | None = None) -> np.ndarray:
    """The driver's (status, u) rows for `samples` (rows of t, x), natively or under `emulator`."""
    command = [emulator, str(binary)] if emulator else [str(binary)]
    completed = subprocess.run(
        command, input=np.ascontiguousarray(samples, dtype="<f8").tobytes(), capture_output=True, check=False
    )
    if completed.returncode != 0:
        raise ConfigurationError(f"the driver {binary.name} failed: {completed.stderr.decode(errors='replace')[:200]}")
    return np.frombuffer(completed.stdout, dtype="<f8").reshape(-1, 1 + n_inputs)


def emulated_arm_driver(files: CFiles, folder: Path) -> tuple[Path, str]:
    """The driver for 32-bit ARM Linux (static, hard float) and the emulator that runs it."""
    binary = build_driver(files, folder, tool("arm-linux-gnueabihf-gcc"), ("-static",))
    return binary, tool("qemu-arm")

"""`export_c`: a controller (an object, a controller file, or an experiment file's) as the C
files NAME.h, NAME.c and a README in an output folder."""

from __future__ import annotations

import keyword
import re
from dataclasses import dataclass
from pathlib import Path

from fotsm import _io
from fotsm.controllers.base import SampledController
from fotsm.errors import ConfigurationError
from fotsm.export.files import CFiles, controller_files
from fotsm.files.controller_file import load_controller
from fotsm.files.experiment_file import load_experiment
from fotsm.files.overrides import Override
from fotsm.simulation.experiment import Experiment
from fotsm.transpile.cir import C_KEYWORDS
from fotsm.transpile.precision import precision_named

IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
#: What a prefix must not be: a C99 keyword, or `math` (whose functions a prefix would shadow).
C_RESERVED = C_KEYWORDS | {"math"}
#: The significant length of an external identifier that C99 guarantees, less the longest suffix.
MAX_NAME = 31 - len("_reset")


@dataclass(frozen=True)
class CExport:
    """What `export_c` wrote: the folder, the files and the emitted code."""

    folder: Path
    header: Path
    source: Path
    readme: Path
    files: CFiles
    tables: Path


def check_name(name: str) -> str:
    """`name` if it can prefix the exported C names: a C identifier, not a keyword."""
    if (
        not isinstance(name, str)
        or not IDENTIFIER.fullmatch(name)
        or name.lower() in C_RESERVED
        or keyword.iskeyword(name)
        or len(name) > MAX_NAME
    ):
        raise ConfigurationError(
            f"name must be a C identifier (a letter, then letters, digits or _; at most {MAX_NAME} characters; "
            f"not a C keyword); got {name!r}"
        )
    return name


def c_files(controller: SampledController, name: str, precision: str = "double", frozen: bool = False) -> CFiles:
    """The C files of `controller` (in its current state), without writing them."""
    return controller_files(controller, check_name(name), precision_named(precision), frozen)


def export_c(
    controller: SampledController, name: str, folder: str | Path, precision: str = "double", frozen: bool = False
) -> CExport:
    """Write NAME.h, NAME.c, NAME_tables.c and README.md of `controller` into `folder`
    (created if need be)."""
    files = c_files(controller, name, precision, frozen)
    target = _io.check_writable_folder(folder, "the output folder")
    paths = (target / f"{name}.h", target / f"{name}.c", target / "README.md", target / f"{name}_tables.c")
    for path, text in zip(paths, (files.header, files.source, readme(files, frozen), files.tables), strict=True):
        _io.write_text(path, text)
    return CExport(target, paths[0], paths[1], paths[2], files, paths[3])


def load_source(path: str | Path, overrides: tuple[Override, ...] = ()) -> tuple[SampledController, Experiment | None]:
    """The controller of a controller file (.json, with its learned state) or of an
    experiment file (.toml with `overrides` set, with its experiment, for verification)."""
    source = Path(path)
    if source.suffix == ".toml":
        _, experiment = load_experiment(source, overrides)
        controller = experiment.controller
        if not isinstance(controller, SampledController):
            raise ConfigurationError(f"{source}: C export takes fotsm's own controllers; got {type(controller).__name__}")
        return controller, experiment
    return load_controller(source), None


def readme(files: CFiles, frozen: bool) -> str:
    """The README of the output folder: what the files are and how to build and call them."""
    law, name, precision = files.law, files.name, files.precision
    single = " -Wdouble-promotion" if precision.name == "single" else ""
    return f"""# {name}: {law.title}

{law.equations} Exported by fotsm (`fotsm export-c`) from the kernels of its law, in
{precision.name} precision ({precision.ctype}); network weights {"frozen" if frozen else "adapting on the target"}.

- `{name}.h`, `{name}.c`: C99, no heap, no global mutable state; includes only `<math.h>`,
  `<stdint.h>`, `<stddef.h>`. `{name}_tables.c`: the named entries of the parameters and of
  the state (`{name}_params_table`, `{name}_state_table`), for wrappers that expose them.
- `{name}_state` is yours (`values`: the packed state vector, named by `{name.upper()}_S_...`;
  `log`): `{name}_init(&state)` sets it to the state at export (learned weights included),
  `{name}_reset(&state)` to the design's initial state.
- `int {name}_step(&state, t, x, u)`: one sample at time t from the measured state x
  ({law.n_states} values), writing u ({law.n_inputs} value(s)). It returns `{name.upper()}_OK` (0),
  or `{name.upper()}_NONFINITE_INPUT` (1), `{name.upper()}_SINGULAR_INPUT_GAIN` (2),
  `{name.upper()}_NONFINITE_CONTROL` (3) and then leaves u and the state as they were: u is never NaN.
- `state.log` holds {", ".join(law.log_names) or "nothing"} of the last good sample.
- `int {name}_step_with(params, &state, t, x, u)`: the same with the parameters `params`
  ({name.upper()}_N_PARAMS values laid out as `{name}_default_params`, named by `{name.upper()}_P_...`); the
  entries marked fixed at export are fixed in the code, every other is read from `params`.

Build (no warnings with these flags; keep floating-point contraction off, as fotsm's code has it,
so that the results match Python's):

    cc -std=c99 -O2 -ffp-contract=off -Wall -Wextra -pedantic -Wconversion{single} -c {name}.c
    arm-none-eabi-gcc -std=c99 -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2 -c {name}.c

Link with the math library (`-lm`) where it is separate.
"""

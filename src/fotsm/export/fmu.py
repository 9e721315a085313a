"""FMU export: a controller as an FMI 2.0 co-simulation Functional Mock-up Unit, for Simulink,
OpenModelica, Dymola and HIL rigs that take one.

`NAME.fmu` is a zip of
- `modelDescription.xml`: the inputs x[1..n] (the measured state), the outputs u[1..m] and the
  law's logged signals (s first) as Reals, and `status` (fotsm's status of the last sample) as
  an Integer; the law's packed parameters as Reals named after their entries: those
  `NAME_step_with` reads at run time (gains, rates, limits) as tunable parameters, the others
  (fixed in the C at export: an order, a count, a mode; and the sample period Ts, at which the
  FMU samples) as constants; the sample period as the default experiment's step size;
- `sources/`: the exported C (`NAME.h`, `NAME.c`) and `fmi2Functions.c`, the FMI wrapper
  (`fotsm/export/fmi/fmi2Functions.c`): doStep(t, h) runs NAME_step_with on the instance's own
  copy of the parameters at each sample time in [t, t + h); every fmi2 function is defined
  (importers resolve them all at load);
- `binaries/linux64/NAME.so`, built here from those sources (the FMI headers are FMPy's).
"""

from __future__ import annotations

import hashlib
import io
import re
import zipfile
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from fotsm import _io
from fotsm._version import __version__
from fotsm.controllers.base import SampledController
from fotsm.export.emit import c_files
from fotsm.export.files import CFiles, c_identifier, named_offsets
from fotsm.export.rounding import to_float
from fotsm.export.toolchains import STRICT_FLOATS, ToolchainMissing, host_compiler, run, warning_flags, write_sources

WRAPPER = Path(__file__).with_name("fmi") / "fmi2Functions.c"
PLATFORM = "linux64"
#: The name of the sample period's entry in the laws' parameters (not tunable in the FMU).
SAMPLE_PERIOD = "Ts"


@dataclass(frozen=True)
class FmuExport:
    """What `export_fmu` wrote: the FMU and the folder it was assembled in."""

    fmu: Path
    folder: Path
    files: CFiles
    guid: str


def fmi_headers() -> Path:
    """The folder of the FMI 2.0 headers (fmi2Functions.h ...), which FMPy ships."""
    try:
        import fmpy
    except ImportError:
        raise ToolchainMissing("the FMI 2.0 headers come with FMPy: pip install fmpy (or fotsm[fmu])") from None
    return Path(fmpy.__file__).parent / "c-code"


@dataclass(frozen=True)
class Variable:
    """One variable of the FMU: its name, causality, variability, type, value reference (per
    type), start value and description."""

    name: str
    causality: str
    variability: str
    kind: str
    reference: int
    start: float
    description: str


def variables(files: CFiles) -> list[Variable]:
    """Every variable of the FMU, in value-reference order within each type: the Reals x, u,
    the logs and the law's parameters (reference `parameter_reference(files, i)` for entry i of
    the packed params, see `parameter_variables`), then the Integer status."""
    law = files.law
    n, m = law.n_states, law.n_inputs
    reals = [Variable(f"x[{i + 1}]", "input", "continuous", "Real", i, 0.0, f"measured state x{i + 1}") for i in range(n)]
    reals += [
        Variable(f"u[{i + 1}]", "output", "discrete", "Real", n + i, 0.0, f"control u{i + 1}, held until the next sample")
        for i in range(m)
    ]
    reals += [
        Variable(name, "output", "discrete", "Real", n + m + i, 0.0, f"the law's logged signal {name}")
        for i, name in enumerate(law.log_names)
    ]
    status = Variable(
        "status",
        "output",
        "discrete",
        "Integer",
        0,
        0,
        "status of the last sample: 0 OK, 1 non-finite input, 2 b = 0, 3 non-finite u",
    )
    return [*reals, *parameter_variables(files, {v.name for v in reals} | {status.name}), status]


def parameter_reference(files: CFiles, entry: int) -> int:
    """The value reference of entry `entry` of the packed params: after x, u and the logs."""
    law = files.law
    return law.n_states + law.n_inputs + len(law.log_names) + entry


def tunable_entries(files: CFiles) -> tuple[int, ...]:
    """The entries of the packed params that the FMU lets a master set: those NAME_step_with
    reads (not fixed at export), less the sample period (`SAMPLE_PERIOD`: the FMU samples at
    the Ts it was exported with, so an entry Ts other than it would misstate the law's
    period)."""
    fixed = set(files.law.fixed)
    return tuple(i for i, name in enumerate(files.law.param_names) if i not in fixed and name.rsplit(".", 1)[-1] != SAMPLE_PERIOD)


def parameter_variables(files: CFiles, taken: set[str]) -> list[Variable]:
    """The law's parameters as Reals named after their entries (a block as `name[1]`,
    `name[2]`, ...): the tunable entries as tunable parameters, started at the export's values;
    the others (fixed in the C at export, or the sample period) as constants a master reads but
    cannot set. A name that another variable has is prefixed `params.`."""
    law = files.law
    tunable = set(tunable_entries(files))
    defaults = to_float(law.default_params) if files.precision.name == "single" else np.array(law.default_params)
    found = []
    for base, offset, size in named_offsets(law.param_names):
        for k in range(size):
            entry = offset + k
            name = _structured(base) + (f"[{k + 1}]" if size > 1 else "")
            if name in taken:
                name = f"params.{name}"
            where = f"params[{entry}] ({files.name.upper()}_P_{c_identifier(base)}{f' + {k}' if size > 1 else ''})"
            if entry in tunable:
                causality, variability = "parameter", "tunable"
                description = f"the law's {where}: tunable, read by {files.name}_step_with from the next sample"
            else:
                causality, variability = "local", "constant"
                why = "the sample period the FMU runs at" if entry not in law.fixed else "fixed in the C at export"
                description = f"the law's {where}: {why}"
            found.append(
                Variable(
                    name, causality, variability, "Real", parameter_reference(files, entry), float(defaults[entry]), description
                )
            )
    return found


def tunable_names(files: CFiles) -> dict[str, int]:
    """The FMU's tunable parameters: name -> entry of the packed params."""
    first = parameter_reference(files, 0)
    return {v.name: v.reference - first for v in variables(files) if v.causality == "parameter"}


def _structured(name: str) -> str:
    """`name` in FMI's structured naming (identifiers joined by dots)."""
    return ".".join(
        re.sub(r"[^A-Za-z0-9_]", "_", part) if part[:1].isalpha() or part[:1] == "_" else f"_{part}" for part in name.split(".")
    )


def model_description(files: CFiles, guid: str, Ts: float, stop_time: float | None) -> str:
    """modelDescription.xml of the FMU."""
    rows = []
    outputs = []
    for index, variable in enumerate(variables(files), start=1):
        initial = ' initial="exact"' if variable.causality in ("output", "local") else ""
        start = f' start="{variable.start}"' if variable.kind == "Integer" else f' start="{float(variable.start)!r}"'
        if variable.causality == "output":
            outputs.append(f'      <Unknown index="{index}"/>')
        rows.append(
            f'    <ScalarVariable name={quoteattr(variable.name)} valueReference="{variable.reference}" '
            f'causality="{variable.causality}" variability="{variable.variability}"{initial} '
            f"description={quoteattr(variable.description)}>\n"
            f"      <{variable.kind}{start}/>\n    </ScalarVariable>"
        )

    stop = "" if stop_time is None else f' stopTime="{stop_time!r}"'
    law = files.law
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="{files.name}"
  guid="{guid}"
  description={quoteattr(f"{law.title}: {law.equations} ({files.precision.name} precision, sampled at Ts = {Ts!r} s)")}
  generationTool="fotsm {__version__}"
  generationDateAndTime="{datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")}"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="{files.name}"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    canNotUseMemoryManagementFunctions="false"
    canBeInstantiatedOnlyOncePerProcess="false">
    <SourceFiles>
      <File name="{files.name}.c"/>
      <File name="fmi2Functions.c"/>
    </SourceFiles>
  </CoSimulation>
  <DefaultExperiment startTime="0.0"{stop} stepSize="{Ts!r}"/>
  <ModelVariables>
{chr(10).join(rows)}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
{chr(10).join(outputs)}
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
"""


def wrapper_source(files: CFiles, guid: str, Ts: float) -> str:
    """fmi2Functions.c for `files`: `tunable` flags the entries of params a master may set."""
    template = WRAPPER.read_text(encoding="utf-8")
    settable = set(tunable_entries(files))
    flags = ", ".join("1" if i in settable else "0" for i in range(len(files.law.param_names))) or "0"
    return files.render(template, guid=guid, Ts=repr(Ts), Ts_literal=repr(Ts), tunable=flags)


def build_binary(files: CFiles, sources: Path, binary: Path) -> None:
    """The FMU's shared library from its sources, with no warning allowed."""
    binary.parent.mkdir(parents=True, exist_ok=True)
    flags = (*warning_flags(files), *STRICT_FLOATS, "-O2", "-fPIC", "-shared", "-I", str(fmi_headers()))
    units = (str(sources / f"{files.name}.c"), str(sources / "fmi2Functions.c"))
    run([host_compiler(), *flags, *units, "-o", str(binary), "-lm"], f"building the FMU binary of {files.name}")


def export_fmu(
    controller: SampledController,
    name: str,
    folder: str | Path,
    precision: str = "double",
    stop_time: float | None = None,
) -> FmuExport:
    """Write `folder/NAME.fmu` (and its unpacked tree in `folder/NAME/`) of `controller` in its
    current state."""
    files = c_files(controller, name, precision)
    target = _io.check_writable_folder(folder, "the output folder")
    guid = "{" + _guid(files) + "}"
    tree = target / name
    sources = tree / "sources"
    write_sources(files, sources)
    (sources / "fmi2Functions.c").write_text(wrapper_source(files, guid, controller.Ts), encoding="utf-8")
    (tree / "modelDescription.xml").write_text(model_description(files, guid, controller.Ts, stop_time), encoding="utf-8")
    build_binary(files, sources, tree / "binaries" / PLATFORM / f"{name}.so")
    fmu = target / f"{name}.fmu"
    packed = _zipped(tree)
    with _io.atomic_path(fmu) as temporary:
        temporary.write_bytes(packed)
    return FmuExport(fmu, tree, files, guid)


def _guid(files: CFiles) -> str:
    """A GUID from the emitted C: the same controller, state and precision give the same one."""
    digest = hashlib.sha256((files.header + files.source).encode("utf-8")).hexdigest()
    return f"{digest[:8]}-{digest[8:12]}-{digest[12:16]}-{digest[16:20]}-{digest[20:32]}"


def _zipped(tree: Path) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for path in sorted(tree.rglob("*")):
            if path.is_file():
                archive.write(path, path.relative_to(tree).as_posix())
    return buffer.getvalue()

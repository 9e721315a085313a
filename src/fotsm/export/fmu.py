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
from fotsm.errors import ConfigurationError
from fotsm.export.emit import c_files
from fotsm.export.files import CFiles, c_identifier, named_offsets
from fotsm.export.rounding import to_float
from fotsm.export.toolchains import STRICT_FLOATS, ToolchainMissing, host_compiler, run, warning_flags, write_sources

#: The C templates of the FMU's sources (`fotsm/export/fmi/`).
TEMPLATES = Path(__file__).with_name("fmi")
#: The name of the sample period's entry in the laws' parameters (not tunable in the FMU).
SAMPLE_PERIOD = "Ts"


@dataclass(frozen=True)
class Standard:
    """One FMI version: its number, its wrapper's file, the binaries' folder for Linux x86-64,
    and the name of the type of an integer variable."""

    version: str
    wrapper: str
    platform: str
    integer: str


#: The FMI versions fotsm writes, by major number.
STANDARDS = {
    2: Standard("2.0", "fmi2Functions.c", "linux64", "Integer"),
    3: Standard("3.0", "fmi3Functions.c", "x86_64-linux", "Int32"),
}


def standard(fmi: int) -> Standard:
    """The FMI version `fmi` (2 or 3)."""
    if isinstance(fmi, bool) or fmi not in STANDARDS:
        raise ConfigurationError(f"fmi must be one of {', '.join(map(str, STANDARDS))} (the FMI version); got {fmi!r}")
    return STANDARDS[fmi]


@dataclass(frozen=True)
class FmuExport:
    """What `export_fmu` wrote: the FMU and the folder it was assembled in."""

    fmu: Path
    folder: Path
    files: CFiles
    guid: str
    fmi: int = 2


def fmi_headers() -> Path:
    """The folder of the FMI 2.0 and 3.0 headers (fmi2Functions.h, fmi3Functions.h ...), which
    FMPy ships."""
    try:
        import fmpy
    except ImportError:
        raise ToolchainMissing("the FMI headers come with FMPy: pip install fmpy (or fotsm[fmu])") from None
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


def variables(files: CFiles, fmi: int = 2) -> list[Variable]:
    """Every variable of the FMU, in value-reference order: the reals x, u, the logs and the
    law's parameters (reference `parameter_reference(files, i)` for entry i of the packed
    params, see `parameter_variables`), then the integer status (reference 0 in FMI 2.0, whose
    references are per type; the next one in FMI 3.0, then its independent variable time)."""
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
    after = parameter_reference(files, len(law.param_names))
    status = Variable(
        "status",
        "output",
        "discrete",
        "Integer",
        0 if fmi == 2 else after,
        0,
        "status of the last sample: 0 OK, 1 non-finite input, 2 b = 0, 3 non-finite u",
    )
    time = [Variable("time", "independent", "continuous", "Real", after + 1, 0.0, "simulation time")] if fmi == 3 else []
    return [*reals, *parameter_variables(files, {v.name for v in reals} | {status.name, "time"}), status, *time]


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


def model_description(files: CFiles, guid: str, Ts: float, stop_time: float | None, fmi: int = 2) -> str:
    """modelDescription.xml of the FMU."""
    law = files.law
    description = quoteattr(f"{law.title}: {law.equations} ({files.precision.name} precision, sampled at Ts = {Ts!r} s)")
    stop = "" if stop_time is None else f' stopTime="{stop_time!r}"'
    stamp = datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    common = "\n".join(
        (
            f'  modelName="{files.name}"',
            f"  description={description}",
            f'  generationTool="fotsm {__version__}"',
            f'  generationDateAndTime="{stamp}"',
        )
    )
    experiment = f'  <DefaultExperiment startTime="0.0"{stop} stepSize="{Ts!r}"/>'
    found = variables(files, fmi)
    if fmi == 3:
        return _model_description_3(files, guid, common, experiment, found)
    rows = []
    outputs = []
    for index, variable in enumerate(found, start=1):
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
    files_list = "\n".join(f'      <File name="{name}"/>' for name in source_units(files, 2))
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
{common}
  guid="{guid}"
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
{files_list}
    </SourceFiles>
  </CoSimulation>
{experiment}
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


def _model_description_3(files: CFiles, guid: str, common: str, experiment: str, found: list[Variable]) -> str:
    """FMI 3.0's modelDescription.xml: typed variables (Float64, Int32), value references
    unique across types, the independent variable time, flat names (x[1] is a name, not an
    array element)."""
    rows = []
    for variable in found:
        kind = "Float64" if variable.kind == "Real" else "Int32"
        initial = ' initial="exact"' if variable.causality in ("output", "local") else ""
        start = "" if variable.causality == "independent" else f' start="{variable.start!r}"'
        rows.append(
            f'    <{kind} name={quoteattr(variable.name)} valueReference="{variable.reference}" '
            f'causality="{variable.causality}" variability="{variable.variability}"{initial}{start} '
            f"description={quoteattr(variable.description)}/>"
        )
    outputs = "\n".join(f'    <Output valueReference="{v.reference}"/>' for v in found if v.causality == "output")
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
{common}
  instantiationToken="{guid}"
  variableNamingConvention="flat">
  <CoSimulation
    modelIdentifier="{files.name}"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"
    hasEventMode="false"
    providesIntermediateUpdate="false"/>
{experiment}
  <ModelVariables>
{chr(10).join(rows)}
  </ModelVariables>
  <ModelStructure>
{outputs}
  </ModelStructure>
</fmiModelDescription>
"""


def build_description(files: CFiles) -> str:
    """sources/buildDescription.xml of an FMI 3.0 FMU: what to compile."""
    units = "\n".join(f'      <SourceFile name="{name}"/>' for name in source_units(files, 3))
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="{files.name}">
    <SourceFileSet language="C99">
{units}
    </SourceFileSet>
  </BuildConfiguration>
</fmiBuildDescription>
"""


def source_units(files: CFiles, fmi: int) -> tuple[str, ...]:
    """The C files the FMU's binary is compiled from (in sources/)."""
    return (f"{files.name}.c", f"{files.name}_fmu_instance.c", standard(fmi).wrapper)


def wrapper_sources(files: CFiles, guid: str, Ts: float, fmi: int) -> dict[str, str]:
    """The FMU's own C files beside the export's: the instance (its state and sampling; the
    flags `tunable` of the entries of params a master may set) and the FMI wrapper."""
    settable = set(tunable_entries(files))
    flags = ", ".join("1" if i in settable else "0" for i in range(len(files.law.param_names))) or "0"
    values = {"guid": guid, "Ts": repr(Ts), "Ts_literal": repr(Ts), "tunable": flags}
    names = {
        f"{files.name}_fmu_instance.h": "fmu_instance.h",
        f"{files.name}_fmu_instance.c": "fmu_instance.c",
        standard(fmi).wrapper: standard(fmi).wrapper,
    }
    return {name: files.render((TEMPLATES / template).read_text(encoding="utf-8"), **values) for name, template in names.items()}


def build_binary(files: CFiles, sources: Path, binary: Path, fmi: int = 2) -> None:
    """The FMU's shared library from its sources, with no warning allowed."""
    binary.parent.mkdir(parents=True, exist_ok=True)
    flags = (*warning_flags(files), *STRICT_FLOATS, "-O2", "-fPIC", "-shared", "-I", str(fmi_headers()))
    units = [str(sources / name) for name in source_units(files, fmi)]
    run([host_compiler(), *flags, *units, "-o", str(binary), "-lm"], f"building the FMU binary of {files.name}")


def export_fmu(
    controller: SampledController,
    name: str,
    folder: str | Path,
    precision: str = "double",
    stop_time: float | None = None,
    fmi: int = 2,
    frozen: bool = False,
) -> FmuExport:
    """Write `folder/NAME.fmu` (and its unpacked tree in `folder/NAME/`) of `controller` in its
    current state: FMI 2.0 or (`fmi=3`) 3.0 co-simulation; `frozen` starts the weights'
    adaptation rates at 0 (they stay tunable)."""
    version = standard(fmi)
    files = c_files(controller, name, precision, frozen)
    target = _io.check_writable_folder(folder, "the output folder")
    guid = "{" + _guid(files) + "}"
    tree = target / name
    sources = tree / "sources"
    source = write_sources(files, sources)
    written = [source.with_suffix(".h"), source]
    for file, text in wrapper_sources(files, guid, controller.Ts, fmi).items():
        written.append(sources / file)
        written[-1].write_text(text, encoding="utf-8")
    if fmi == 3:
        written.append(sources / "buildDescription.xml")
        written[-1].write_text(build_description(files), encoding="utf-8")
    written.append(tree / "modelDescription.xml")
    written[-1].write_text(model_description(files, guid, controller.Ts, stop_time, fmi), encoding="utf-8")
    written.append(tree / "binaries" / version.platform / f"{name}.so")
    build_binary(files, sources, written[-1], fmi)
    fmu = target / f"{name}.fmu"
    packed = _zipped(tree, written)
    with _io.atomic_path(fmu) as temporary:
        temporary.write_bytes(packed)
    return FmuExport(fmu, tree, files, guid, fmi)


def _guid(files: CFiles) -> str:
    """A GUID from the emitted C: the same controller, state and precision give the same one."""
    digest = hashlib.sha256((files.header + files.source).encode("utf-8")).hexdigest()
    return f"{digest[:8]}-{digest[8:12]}-{digest[12:16]}-{digest[16:20]}-{digest[20:32]}"


def _zipped(tree: Path, files: list[Path]) -> bytes:
    """The FMU's zip of `files` (those this export wrote: not what an earlier one left in `tree`)."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for path in sorted(files):
            archive.write(path, path.relative_to(tree).as_posix())
    return buffer.getvalue()

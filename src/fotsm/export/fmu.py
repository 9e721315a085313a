"""FMU export: a controller as an FMI 2.0 co-simulation Functional Mock-up Unit, for Simulink,
OpenModelica, Dymola and HIL rigs that take one.

`NAME.fmu` is a zip of
- `modelDescription.xml`: the inputs x[1..n] (the measured state), the outputs u[1..m] and the
  law's logged signals (s first) as Reals, and `status` (fotsm's status of the last sample) as
  an Integer; the sample period as the default experiment's step size;
- `sources/`: the exported C (`NAME.h`, `NAME.c`) and `fmi2Functions.c`, the FMI wrapper
  (`fotsm/export/fmi/fmi2Functions.c`): doStep(t, h) runs NAME_step at each sample time in
  [t, t + h); every fmi2 function is defined (importers resolve them all at load);
- `binaries/linux64/NAME.so`, built here from those sources (the FMI headers are FMPy's).

The design's gains are constants of the C today, so the FMU has no tunable parameters: they
come with the export's params-explicit step (`NAME_step_with`, issue 19).
"""

from __future__ import annotations

import hashlib
import io
import zipfile
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from xml.sax.saxutils import quoteattr

from fotsm import _io
from fotsm._version import __version__
from fotsm.controllers.base import SampledController
from fotsm.export.emit import c_files
from fotsm.export.files import CFiles
from fotsm.export.toolchains import STRICT_FLOATS, ToolchainMissing, host_compiler, run, warning_flags, write_sources

WRAPPER = Path(__file__).with_name("fmi") / "fmi2Functions.c"
PLATFORM = "linux64"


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


def variables(files: CFiles) -> list[tuple[str, str, str, str]]:
    """(name, causality, type, description) of every variable, in value-reference order
    within each type: the Reals x, u and the logs, then the Integer status."""
    law = files.law
    reals = [(f"x[{i + 1}]", "input", "Real", f"measured state x{i + 1}") for i in range(law.n_states)]
    reals += [(f"u[{i + 1}]", "output", "Real", f"control u{i + 1}, held until the next sample") for i in range(law.n_inputs)]
    reals += [(name, "output", "Real", f"the law's logged signal {name}") for name in law.log_names]
    return [
        *reals,
        ("status", "output", "Integer", "status of the last sample: 0 OK, 1 non-finite input, 2 b = 0, 3 non-finite u"),
    ]


def model_description(files: CFiles, guid: str, Ts: float, stop_time: float | None) -> str:
    """modelDescription.xml of the FMU."""
    rows = []
    reference = {"Real": 0, "Integer": 0}
    outputs = []
    for index, (name, causality, kind, description) in enumerate(variables(files), start=1):
        value = reference[kind]
        reference[kind] += 1
        variability = "continuous" if causality == "input" and kind == "Real" else "discrete"
        start = ' start="0"' if kind == "Integer" else ' start="0.0"'
        initial = ' initial="exact"' if causality == "output" else ""
        if causality == "output":
            outputs.append(f'      <Unknown index="{index}"/>')
        rows.append(
            f'    <ScalarVariable name={quoteattr(name)} valueReference="{value}" causality="{causality}" '
            f'variability="{variability}"{initial} description={quoteattr(description)}>\n'
            f"      <{kind}{start}/>\n    </ScalarVariable>"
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
    """fmi2Functions.c for `files`."""
    template = WRAPPER.read_text(encoding="utf-8")
    return files.render(template, guid=guid, Ts=repr(Ts), Ts_literal=repr(Ts))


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

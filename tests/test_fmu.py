"""FMU export checked by an independent tool, FMPy: its validation finds no problem, its
simulation fed the states of a fotsm run gives step()'s u bit for bit (double precision), a
closed loop with FMPy driving the FMU reproduces simulate(), every fmi2 function is exported,
the binary allocates nothing itself, and the FMU's states save and restore the controller."""

from __future__ import annotations

import dataclasses
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.export.fmu import export_fmu, fmi_headers
from fotsm.export.fmu_check import FmuController, check_fmu, defined_functions
from fotsm.kernels.status import Status
from helpers import CASE2_FILE, fotsm_cli

pytest.importorskip("fmpy")


def experiment(case: int | str) -> fotsm.Experiment:
    return fotsm.manipulator_experiment(T=0.5) if case == "arm" else fotsm.paper_case(case).replace(T=0.2)


@pytest.mark.parametrize("case", [1, 2, 3, 4, "arm"])
def test_fmpy_validates_the_fmu_and_reproduces_step_and_simulate_bit_for_bit(case: int | str, tmp_path: Path) -> None:
    run = experiment(case)
    written = export_fmu(run.controller, "law", tmp_path, stop_time=run.T)
    checked = check_fmu(written, run.controller, run)
    assert checked.problems == ()
    assert checked.samples == round(run.T / run.controller.Ts) and checked.identical == checked.samples
    assert checked.loop is not None and checked.loop.max_state_difference == 0.0 and checked.loop.stopped < 0
    assert checked.passed


def test_a_single_precision_fmu_follows_the_engine_run(tmp_path: Path) -> None:
    run = experiment(2)
    checked = check_fmu(export_fmu(run.controller, "law", tmp_path, "single"), run.controller, run)
    assert checked.problems == () and checked.passed
    assert checked.loop is not None and 0 < checked.loop.max_state_difference <= 1e-4


def test_the_fmu_holds_the_exported_c_every_fmi2_function_and_allocates_only_through_the_callbacks(tmp_path: Path) -> None:
    run = fotsm.manipulator_experiment()
    written = export_fmu(run.controller, "arm_law", tmp_path)
    with zipfile.ZipFile(written.fmu) as archive:
        names = set(archive.namelist())
        description = archive.read("modelDescription.xml").decode("utf-8")
    assert {
        "modelDescription.xml",
        "sources/arm_law.c",
        "sources/arm_law.h",
        "sources/fmi2Functions.c",
        "binaries/linux64/arm_law.so",
    } <= names
    for name in ("x[1]", "x[4]", "u[1]", "u[2]", "s1", "s2", "status"):
        assert f'name="{name}"' in description
    assert 'stepSize="0.001"' in description and 'modelIdentifier="arm_law"' in description
    declared = set(re.findall(r"typedef\s+\w+\*?\s+(fmi2\w+)TYPE", (fmi_headers() / "fmi2FunctionTypes.h").read_text()))
    binary = written.folder / "binaries" / "linux64" / "arm_law.so"
    assert len(declared) >= 40 and declared <= defined_functions(binary)
    undefined = subprocess.run(["nm", "-D", "--undefined-only", str(binary)], capture_output=True, text=True, check=True).stdout
    assert not {"malloc", "calloc", "realloc", "free"} & {line.split()[-1].split("@")[0] for line in undefined.splitlines()}


def test_fmu_states_restore_the_controller_and_a_bad_input_holds_u(tmp_path: Path) -> None:
    run = experiment(1)
    master = FmuController(export_fmu(run.controller, "law", tmp_path))
    master.reset()
    slave = master._slave
    x = np.array([0.5, 0.1])
    for k in range(50):
        assert master.step(k * 1e-4, x * (1 - 1e-3 * k)) == Status.OK
    saved = slave.getFMUstate()
    serialized = slave.serializeFMUstate(saved)
    later = [master.step(k * 1e-4, x * (1 - 1e-3 * k)) == Status.OK and master.u[0] for k in range(50, 80)]
    slave.setFMUstate(saved)
    assert [master.step(k * 1e-4, x * (1 - 1e-3 * k)) == Status.OK and master.u[0] for k in range(50, 80)] == later
    slave.setFMUstate(slave.deSerializeFMUstate(serialized))
    assert [master.step(k * 1e-4, x * (1 - 1e-3 * k)) == Status.OK and master.u[0] for k in range(50, 80)] == later
    held = master.u
    assert master.step(80 * 1e-4, np.array([np.nan, 0.1])) == Status.NONFINITE_INPUT
    assert np.array_equal(master.u, held)
    slave.freeFMUstate(saved)
    master.close()


def test_fotsm_export_fmu_checks_with_fmpy_and_refuses_a_bad_name(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    file = tmp_path / "case2.toml"
    file.write_text(CASE2_FILE.replace("T = 3.0", "T = 0.5"), encoding="utf-8")
    code, stdout, stderr = fotsm_cli(
        capsys, monkeypatch, "export-fmu", str(file), "--name", "c2", "--out", str(tmp_path), "--check"
    )
    assert code == 0, stderr
    assert "FMPy validate_fmu: no problem" in stdout and "at 500 of 500 samples" in stdout and "FMU check passed" in stdout
    assert (tmp_path / "c2.fmu").is_file()
    code, _, stderr = fotsm_cli(capsys, monkeypatch, "export-fmu", str(file), "--name", "2bad", "--out", str(tmp_path))
    assert code == 2 and "name must be a C identifier" in stderr and len(stderr.strip().splitlines()) == 1


@pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake is not installed (Debian package cmake): FMPy builds with it")
def test_fmpy_builds_the_binary_from_the_fmus_sources_alone_and_it_gives_the_same_u(tmp_path: Path) -> None:
    from fmpy.build import build_platform_binary

    run = experiment(2)
    written = export_fmu(run.controller, "law", tmp_path / "ours", stop_time=run.T)
    tree = tmp_path / "rebuilt"
    with zipfile.ZipFile(written.fmu) as archive:
        archive.extractall(tree)
    shutil.rmtree(tree / "binaries")
    (tmp_path / "cmake").mkdir()
    build_platform_binary(str(tree.resolve()), build_dir=str(tmp_path / "cmake"))
    rebuilt = dataclasses.replace(written, fmu=tmp_path / "rebuilt.fmu")
    shutil.make_archive(str(rebuilt.fmu.with_suffix("")), "zip", tree)
    rebuilt.fmu.with_suffix(".zip").rename(rebuilt.fmu)
    checked = check_fmu(rebuilt, run.controller, run)
    assert checked.problems == () and checked.identical == checked.samples > 0

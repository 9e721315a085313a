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


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("case", [1, 2, 3, 4, "arm"])
def test_fmpy_validates_the_fmu_and_reproduces_step_and_simulate_bit_for_bit(case: int | str, fmi: int, tmp_path: Path) -> None:
    run = experiment(case)
    written = export_fmu(run.controller, "law", tmp_path, stop_time=run.T, fmi=fmi)
    checked = check_fmu(written, run.controller, run)
    assert checked.problems == ()
    for opened in (checked.opened, checked.tuned):
        assert opened is not None and opened.samples == round(run.T / run.controller.Ts) and opened.identical == opened.samples
    assert checked.tuned is not None and checked.tuned.changed > 0.9 * checked.tuned.samples
    assert checked.loop is not None and checked.loop.max_state_difference == 0.0 and checked.loop.stopped < 0
    assert checked.passed


def test_a_single_precision_fmu_follows_the_engine_run(tmp_path: Path) -> None:
    run = experiment(2)
    checked = check_fmu(export_fmu(run.controller, "law", tmp_path, "single"), run.controller, run)
    assert checked.problems == () and checked.passed
    assert checked.loop is not None and 0 < checked.loop.max_state_difference <= 1e-4


@pytest.mark.parametrize(("fmi", "platform", "functions"), [(2, "linux64", 40), (3, "x86_64-linux", 70)])
def test_the_fmu_holds_the_exported_c_every_fmi_function_and_allocates_only_as_its_standard_says(
    fmi: int, platform: str, functions: int, tmp_path: Path
) -> None:
    run = fotsm.manipulator_experiment()
    export_fmu(run.controller, "arm_law", tmp_path, fmi=3 if fmi == 2 else 2)  # an earlier export of the other version
    written = export_fmu(run.controller, "arm_law", tmp_path, fmi=fmi)
    with zipfile.ZipFile(written.fmu) as archive:
        names = set(archive.namelist())
        description = archive.read("modelDescription.xml").decode("utf-8")
    expected = {
        "modelDescription.xml",
        "sources/arm_law.c",
        "sources/arm_law.h",
        "sources/arm_law_fmu_instance.c",
        "sources/arm_law_fmu_instance.h",
        f"sources/fmi{fmi}Functions.c",
        f"binaries/{platform}/arm_law.so",
    }
    assert names == expected | ({"sources/buildDescription.xml"} if fmi == 3 else set())  # nothing the other export left
    for name in ("x[1]", "x[4]", "u[1]", "u[2]", "s1", "s2", "status", "joint1.gain", "joint2.beta[2]"):
        assert f'name="{name}"' in description
    assert f'fmiVersion="{fmi}.0"' in description
    assert 'stepSize="0.001"' in description and 'modelIdentifier="arm_law"' in description
    types = (fmi_headers() / f"fmi{fmi}FunctionTypes.h").read_text()
    declared = set(re.findall(rf"typedef\s+[\w ]+\*?\s*(fmi{fmi}\w+)TYPE\s*\(", types))
    binary = written.folder / "binaries" / platform / "arm_law.so"
    assert len(declared) >= functions and declared <= defined_functions(binary)
    undefined = subprocess.run(["nm", "-D", "--undefined-only", str(binary)], capture_output=True, text=True, check=True).stdout
    called = {line.split()[-1].split("@")[0] for line in undefined.splitlines()}
    # FMI 2.0 allocates through fmi2Instantiate's callbacks; FMI 3.0 gives no callbacks: calloc and free
    assert not {"malloc", "realloc"} & called and (not {"calloc", "free"} & called if fmi == 2 else {"calloc", "free"} <= called)


@pytest.mark.parametrize("fmi", [2, 3])
def test_fmu_states_restore_the_controller_and_a_bad_input_holds_u(fmi: int, tmp_path: Path) -> None:
    run = experiment(1)
    master = FmuController(export_fmu(run.controller, "law", tmp_path, fmi=fmi))
    master.reset()
    x = np.array([0.5, 0.1])
    for k in range(50):
        assert master.step(k * 1e-4, x * (1 - 1e-3 * k)) == Status.OK
    saved = master.save()
    serialized = master.serialize(saved)
    later = [master.step(k * 1e-4, x * (1 - 1e-3 * k)) == Status.OK and master.u[0] for k in range(50, 80)]
    master.restore(saved)
    assert [master.step(k * 1e-4, x * (1 - 1e-3 * k)) == Status.OK and master.u[0] for k in range(50, 80)] == later
    copied = master.deserialize(serialized)
    master.restore(copied)
    assert [master.step(k * 1e-4, x * (1 - 1e-3 * k)) == Status.OK and master.u[0] for k in range(50, 80)] == later
    held = master.u
    assert master.step(80 * 1e-4, np.array([np.nan, 0.1])) == Status.NONFINITE_INPUT
    assert np.array_equal(master.u, held)
    master.free(saved)
    master.free(copied)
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
    assert "every tunable parameter" in stdout
    code, stdout, stderr = fotsm_cli(
        capsys, monkeypatch, "export-fmu", str(file), "--name", "c3", "--out", str(tmp_path), "--fmi", "3", "--frozen", "--check"
    )
    assert code == 0, stderr
    assert "at 500 of 500 samples" in stdout and "FMU check passed" in stdout
    code, _, stderr = fotsm_cli(capsys, monkeypatch, "export-fmu", str(file), "--out", str(tmp_path), "--fmi", "4")
    assert code == 2 and "fmi must be one of 2, 3" in stderr and len(stderr.strip().splitlines()) == 1
    assert (tmp_path / "c2.fmu").is_file()
    code, _, stderr = fotsm_cli(capsys, monkeypatch, "export-fmu", str(file), "--name", "2bad", "--out", str(tmp_path))
    assert code == 2 and "name must be a C identifier" in stderr and len(stderr.strip().splitlines()) == 1


@pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake is not installed (Debian package cmake): FMPy builds with it")
@pytest.mark.parametrize("fmi", [2, 3])
def test_fmpy_builds_the_binary_from_the_fmus_sources_alone_and_it_gives_the_same_u(fmi: int, tmp_path: Path) -> None:
    from fmpy.build import build_platform_binary

    run = experiment(2)
    written = export_fmu(run.controller, "law", tmp_path / "ours", stop_time=run.T, fmi=fmi)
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
    assert checked.problems == () and checked.opened is not None and checked.opened.identical == checked.opened.samples > 0

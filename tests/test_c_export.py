"""C export: the emitted C99 against each controller's own step() (software in the loop).

In double precision every good sample must be bit-identical to Python's (u and the whole
state), with no flipped sign of s and the same status on bad samples; in single precision
the closed loop must give Python's band and convergence time within stated margins. The
host compiler builds the code with every warning an error; tests that need the ARM
toolchains or clang skip with the reason when they are not installed.
"""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import fotsm
from fotsm.catalog.controllers import KINDS, build_controller
from fotsm.catalog.plants import builtin_plant
from fotsm.errors import ConfigurationError, ControllerFileError, PerformanceWarning, TranspileError
from fotsm.export import c_files, export_c, load_source
from fotsm.export.toolchains import (
    ToolchainMissing,
    build_cortex_m4,
    build_driver,
    build_shared,
    emulated_arm_driver,
    host_compiler,
    run_driver,
)
from fotsm.export.verify import (
    closed_loop,
    compare,
    frozen_twin,
    load_c_controller,
    random_excursions,
    trajectory_samples,
    verify_export,
)
from fotsm.kernels.status import Status
from fotsm.studies.compare.design import comparison_plant, matched_design
from helpers import CASE2_FILE, assert_identical, fotsm_cli
from kinds import IMPLICIT_EXAMPLES, KIND_EXAMPLES

pytest.importorskip("cffi")
try:
    host_compiler()
except ToolchainMissing as missing:  # pragma: no cover - CI installs gcc
    pytest.skip(str(missing), allow_module_level=True)


def contenders(case: int) -> list[tuple[str, fotsm.SampledController, fotsm.Plant]]:
    plant = comparison_plant(case)
    design = matched_design(case, plant)
    return [(c.label, build_controller(c.kind, plant, 1e-4, **c.params), plant) for c in design.contenders]


CHAIN = [(case, label) for case in (1, 2, 3, 4) for label, _, _ in contenders(case)]


@pytest.mark.parametrize(("case", "label"), CHAIN)
def test_every_chain_controller_is_bit_identical_in_double(case: int, label: str) -> None:
    _, controller, plant = next(c for c in contenders(case) if c[0] == label)
    files = c_files(controller, "law")
    run = fotsm.Experiment(plant, controller, fotsm.paper_case(case).x0, 0.8)
    along = compare(controller, load_c_controller(files), trajectory_samples(run))
    assert along.samples == 8000 and along.failed_samples == 0
    assert_identical(along)
    excursions = compare(controller, load_c_controller(files), random_excursions(plant.n_states, 1.0, Ts=1e-4))
    assert excursions.failed_samples >= excursions.samples // 100  # the non-finite samples, refused by both
    assert_identical(excursions)


@pytest.mark.parametrize(
    ("kind", "model_scale"),
    [("decentralised-model-free", 1.0), ("multi-joint-model-based", 1.0), ("multi-joint-model-based", 0.7)],
)
def test_the_joint_space_laws_are_bit_identical_on_the_two_link_arm(kind: str, model_scale: float) -> None:
    run = fotsm.manipulator_experiment(kind, model_scale=model_scale, T=3.0)
    files = c_files(run.controller, "arm")
    assert_identical(compare(run.controller, load_c_controller(files), trajectory_samples(run)))
    assert_identical(compare(run.controller, load_c_controller(files), random_excursions(4, 1.0)))
    loop = closed_loop(run, load_c_controller(files))
    assert loop.max_state_difference == 0.0 and loop.t_conv == loop.engine_t_conv


ODD_PLANT = {
    "f": "a*sin(x1)*cos(x2) - x2*abs(x2) + exp(-x1**2) + sqrt(1 + x2**2) + abs(x1)**0.5 + (1 + x1**2)**0.25"
    " + sig(x1, 0.7) + atan2(x2, 1 + x1**2) + tanh(x1) + log(2 + cos(x1)) + max(x1, x2) - min(0, x2)"
    " + sign(x1)*x2**3 + x1**2.0 + (2 + x2**2)**-1 + 1/(3 + x1**2) + log10(4 + sinh(x1)**2) + cosh(0.1*x2)"
    " + atan(x1) + asin(0.5*tanh(x2)) + acos(0.2*tanh(x1)) + tan(0.3*tanh(x1)) + t**0",
    "b": "2 + 0.5*cos(x1 + t) + x2**2/(1 + x2**2)",
    "parameters": {"a": 1.5},
}


def test_a_plant_from_expressions_outside_the_paper_is_bit_identical() -> None:
    plant = fotsm.ExpressionSystem(2, f=ODD_PLANT["f"], d="0.2*cos(3*t)", b=ODD_PLANT["b"], parameters=ODD_PLANT["parameters"])
    controller = build_controller("model-based", plant, 1e-3, alpha="9/16", beta=[10, 7], k_eta=3, gamma=50)
    files = c_files(controller, "odd")
    assert "x1**" not in files.source and "sin(x[0])" in files.source
    run = fotsm.Experiment(plant, controller, [0.8, -0.5], 3.0)
    assert_identical(compare(controller, load_c_controller(files), trajectory_samples(run)))
    loop = closed_loop(run, load_c_controller(files))
    assert loop.max_state_difference == 0.0 and loop.band == loop.engine_band


@pytest.mark.parametrize("case", [1, 2, 3, 4, "arm"])
def test_the_closed_loop_in_double_is_the_engine_run_and_single_keeps_band_and_convergence(case: int | str) -> None:
    run = fotsm.manipulator_experiment(T=4.0) if case == "arm" else fotsm.paper_case(case).replace(T=4.0)
    double = closed_loop(run, load_c_controller(c_files(run.controller, "d")))
    assert double.max_state_difference == 0.0 and double.band == double.engine_band
    single = closed_loop(run, load_c_controller(c_files(run.controller, "s", "single")))
    assert single.stopped < 0
    assert abs(single.t_conv - single.engine_t_conv) <= 0.01
    assert single.band <= 2.0 * single.engine_band + 1e-6


def test_frozen_weights_stay_as_exported_and_follow_python_with_weights_that_cannot_move() -> None:
    run = fotsm.paper_case(2).replace(T=1.0)
    controller = run.controller
    fotsm.simulate(run)
    for t, x in trajectory_samples(run):
        controller.step(t, x)
    learned = controller.weights
    assert np.max(np.abs(learned)) > 0
    files = c_files(controller, "frozen", frozen=True)
    c = load_c_controller(files)
    assert_identical(compare(frozen_twin(controller), c, trajectory_samples(run), controller.state))
    assert np.array_equal(c.flat_state()[4:], learned)
    single = load_c_controller(c_files(controller, "frozen_single", "single", frozen=True))
    assert single.step(0.0, np.array([0.5, 0.1])) == 0 and np.allclose(single.flat_state()[4:], learned, rtol=1e-6)


def test_a_bad_sample_returns_its_status_and_leaves_u_and_the_state_unchanged() -> None:
    c = load_c_controller(c_files(fotsm.paper_case(1).controller, "guard"))
    assert c.step(0.0, np.array([0.5, 0.1])) == 0
    u, state = c.u, c.flat_state()
    for bad in (math.nan, math.inf, -math.inf):
        assert c.step(1e-4, np.array([bad, 0.1])) == 1
        assert np.array_equal(c.u, u) and np.array_equal(c.flat_state(), state)
    singular = fotsm.ModelBasedController(fotsm.FOTSMManifold([10, 7], 0.5625), f=0.0, b=0.0, k_eta=3, gamma=50, Ts=1e-4)
    assert load_c_controller(c_files(singular, "zero_b")).step(0.0, np.array([0.5, 0.1])) == 2


def test_init_is_the_exported_state_and_reset_the_design_initial_state() -> None:
    run = fotsm.paper_case(4).replace(T=0.5)
    controller = run.controller
    for t, x in trajectory_samples(run):
        controller.step(t, x)
    c = load_c_controller(c_files(controller, "resume"))
    assert np.array_equal(c.flat_state(), controller.state)
    c.reset()
    assert np.array_equal(c.flat_state(), controller.law_parts().initial_state)


def test_the_code_includes_only_the_allowed_headers_and_has_no_mutable_globals() -> None:
    for kind_files in (
        c_files(fotsm.paper_case(1).controller, "mb", "single"),
        c_files(fotsm.manipulator_experiment().controller, "joint"),
    ):
        includes = set(re.findall(r"#include [<\"]([^>\"]+)", kind_files.header + kind_files.source))
        assert includes <= {"math.h", "stdint.h", "stddef.h", f"{kind_files.name}.h"}
        for line in kind_files.source.splitlines():
            if line.startswith("static ") and "(" not in line:
                assert line.startswith("static const "), line
        assert "malloc" not in kind_files.source and "Eq. (2)" in kind_files.source
        for status in (Status.OK, Status.NONFINITE_INPUT, Status.SINGULAR_INPUT_GAIN, Status.NONFINITE_CONTROL):
            assert f"{kind_files.name.upper()}_{status.name} = {int(status)}," in kind_files.header


@pytest.mark.skipif(shutil.which("clang") is None, reason="clang is not installed (Debian package clang)")
@pytest.mark.parametrize("precision", ["double", "single"])
def test_clang_compiles_every_law_without_warnings(precision: str, tmp_path: Path) -> None:
    controllers = [controller for case in (2, 3) for _, controller, _ in contenders(case)]
    controllers += [
        fotsm.manipulator_experiment(kind).controller for kind in ("decentralised-model-free", "multi-joint-model-based")
    ]
    for i, controller in enumerate(controllers):
        library = build_shared(c_files(controller, f"law{i}", precision), tmp_path / str(i), shutil.which("clang"))
        assert library.is_file()


def arm_tool(name: str) -> str:
    found = shutil.which(name)
    if found is None:
        pytest.skip(f"{name} is not installed (Debian packages gcc-arm-none-eabi, gcc-arm-linux-gnueabihf, qemu-user)")
    return found


def test_single_precision_builds_for_a_cortex_m4_without_warnings(tmp_path: Path) -> None:
    arm_tool("arm-none-eabi-gcc")
    controllers = [controller for _, controller, _ in contenders(2)]
    controllers += [
        fotsm.manipulator_experiment(kind).controller for kind in ("decentralised-model-free", "multi-joint-model-based")
    ]
    sizes = [
        build_cortex_m4(c_files(controller, f"m4_{i}", "single"), tmp_path / str(i)) for i, controller in enumerate(controllers)
    ]
    assert all(0 < s.text < 8192 and s.bss == 0 for s in sizes)


def test_the_emulated_arm_run_agrees_with_the_host_single_precision_run(tmp_path: Path) -> None:
    arm_tool("arm-linux-gnueabihf-gcc")
    arm_tool("qemu-arm")
    for case in (1, 2):
        run = fotsm.paper_case(case).replace(T=1.0)
        files = c_files(run.controller, "emulated", "single")
        samples = np.array([[t, *x] for t, x in trajectory_samples(run)])
        host = run_driver(build_driver(files, tmp_path / f"host{case}", host_compiler()), samples, 1)
        binary, qemu = emulated_arm_driver(files, tmp_path / f"arm{case}")
        arm = run_driver(binary, samples, 1, qemu)
        assert host.shape == arm.shape == (samples.shape[0], 2)
        assert np.all(host[:, 0] == 0)
        assert np.array_equal(arm, host)  # the same IEEE single arithmetic and libm results, bit for bit


@pytest.mark.parametrize(
    ("kind", "plant_name", "params"),
    [(kind.name, *KIND_EXAMPLES[kind.name]) for kind in KINDS] + list(IMPLICIT_EXAMPLES.values()),
    ids=[kind.name for kind in KINDS] + [f"{label} implicit" for label in IMPLICIT_EXAMPLES],
)
def test_every_kind_of_the_catalog_exports_and_is_bit_identical(kind: str, plant_name: str, params: dict[str, Any]) -> None:
    plant = builtin_plant(plant_name)
    controller = build_controller(kind, plant, 1e-3, **params)
    files = c_files(controller, "kind")
    run = fotsm.Experiment(plant, controller, np.full(plant.n_states, 0.3), 0.5)
    along = compare(controller, load_c_controller(files), trajectory_samples(run))
    assert along.samples >= 499 and along.failed_samples == 0
    assert_identical(along)
    assert_identical(compare(controller, load_c_controller(files), random_excursions(plant.n_states, 1.0)))


def test_export_writes_the_four_files_and_the_cli_verifies(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    written = export_c(fotsm.paper_case(2).controller, "case2", tmp_path / "out")
    assert {p.name for p in (tmp_path / "out").iterdir()} == {"case2.h", "case2.c", "case2_tables.c", "README.md"}
    assert "case2_step" in written.readme.read_text()
    code, out, err = fotsm_cli(
        capsys,
        monkeypatch,
        "export-c",
        "examples/paper_case2.toml",
        "--name",
        "mf",
        "--out",
        str(tmp_path / "cli"),
        "--verify",
        "--json",
    )
    assert code == 0, err
    report = json.loads(out)
    assert report["verification"]["passed"] and report["verification"]["trajectory"]["bit_identical"] == 100000


def test_the_continuous_twisting_exports_from_its_kernels_and_verifies_bit_for_bit(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """The law added with its declaration only (no C written for it): `fotsm export-c --verify`
    of an experiment file of its kind, on a plant outside the paper's cases."""
    source = tmp_path / "twisting.toml"
    twisting = 'kind = "continuous-twisting"\nk1 = 13.7\nk2 = 8.3\nk3 = 6.3\nk4 = 3.0\nf = "x2**3 - x1"'
    source.write_text(
        CASE2_FILE.replace('f = "x2**3"', 'f = "x2**3 - x1"')
        .replace("x0 = [1.0, 0.0]", "x0 = [0.7, -0.4]")
        .split("[controller]")[0]
        + f"[controller]\n{twisting}\n[simulation]\nTs = 1e-3\nT = 3.0\n"
    )
    code, out, err = fotsm_cli(
        capsys, monkeypatch, "export-c", str(source), "--name", "ct", "--out", str(tmp_path / "c"), "--verify", "--json"
    )
    assert code == 0, err
    verification = json.loads(out)["verification"]
    assert verification["passed"] and verification["failures"] == []
    assert verification["trajectory"]["bit_identical"] == verification["trajectory"]["samples"] == 3000
    assert verification["excursions"]["bit_identical"] == verification["excursions"]["checked"] > 1900
    loop = verification["closed_loop"]
    assert loop["max_state_difference"] == 0.0 and loop["band"] == loop["engine_band"] < 1e-3
    header = (tmp_path / "c" / "ct.h").read_text()
    assert header.startswith("/* The continuous twisting controller at sample period Ts\n")
    assert "CT_P_K = " in header and "CT_P_K_SIZE = 4," in header and "CT_S_ETA = 0," in header


def one_line_error(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, *arguments: str) -> str:
    code, _, err = fotsm_cli(capsys, monkeypatch, "export-c", *arguments)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]


def test_bad_input_gets_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    assert "C identifier" in one_line_error(
        capsys, monkeypatch, "examples/paper_case2.toml", "--name", "2bad-name", "--out", str(tmp_path)
    )
    broken = tmp_path / "broken.json"
    broken.write_text('{"format": "fotsm controller", "vers')
    assert "not a complete controller file" in one_line_error(capsys, monkeypatch, str(broken), "--out", str(tmp_path))
    blocked = tmp_path / "file"
    blocked.write_text("")
    assert "cannot write there" in one_line_error(capsys, monkeypatch, "examples/paper_case2.toml", "--out", str(blocked / "sub"))
    assert "precision" in one_line_error(
        capsys, monkeypatch, "examples/paper_case2.toml", "--precision", "half", "--out", str(tmp_path)
    )


def friction(t, x):  # type: ignore[no-untyped-def]
    """A model function of the user's, which numba compiles: exported from its source."""
    if x[1] > 0.0:
        return 0.3 * x[1] + np.tanh(x[0])
    return 0.5 * x[1] - x[0] ** 3


def uncompilable(t, x):  # type: ignore[no-untyped-def]
    marker = object()  # numba cannot compile a Python object: the Python engine runs this function
    return x[1] if marker else 0.0


def test_a_users_model_function_exports_when_numba_compiles_it_and_is_refused_in_one_line_otherwise() -> None:
    manifold = fotsm.FOTSMManifold([10, 7], 0.5625)
    controller = fotsm.ModelBasedController(manifold, f=friction, b=2.0, k_eta=3, gamma=50, Ts=1e-4)
    assert_identical(compare(controller, load_c_controller(c_files(controller, "users")), random_excursions(2, 1.0)))
    lambda_model = fotsm.ModelBasedController(manifold, f=lambda t, x: x[1] ** 3, k_eta=3, gamma=50, Ts=1e-4)
    with pytest.raises(TranspileError, match=r"^cannot transpile the lambda at test_c_export\.py:\d+: .*write it as a def$"):
        c_files(lambda_model, "lam")
    with pytest.warns(PerformanceWarning):
        python_model = fotsm.ModelBasedController(manifold, f=uncompilable, k_eta=3, gamma=50, Ts=1e-4)
    with pytest.raises(
        ConfigurationError, match=r"prepare step runs on the Python engine: uncompilable is a Python function"
    ) as refused:
        c_files(python_model, "python")
    assert "\n" not in str(refused.value)


def test_a_controller_file_exports_its_learned_weights(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    run = fotsm.paper_case(2).replace(T=0.5)
    for t, x in trajectory_samples(run):
        run.controller.step(t, x)
    fotsm.save_controller(run.controller, tmp_path / "tuned.json")
    loaded, experiment = load_source(tmp_path / "tuned.json")
    assert experiment is None
    assert c_files(loaded, "tuned").source == c_files(run.controller, "tuned").source
    with pytest.raises(ControllerFileError):
        load_source(tmp_path / "missing.json")
    plant_file = tmp_path / "case2.toml"
    plant_file.write_text(CASE2_FILE)
    code, out, err = fotsm_cli(
        capsys,
        monkeypatch,
        "export-c",
        str(tmp_path / "tuned.json"),
        "--out",
        str(tmp_path / "c"),
        "--verify",
        "--experiment",
        str(plant_file),
        "--json",
    )
    assert code == 0, err
    verification = json.loads(out)["verification"]
    assert verification["trajectory"]["bit_identical"] == 30000 and verification["closed_loop"]["max_state_difference"] == 0.0


def test_the_embedded_example_builds_with_the_cross_compiler(tmp_path: Path) -> None:
    arm_tool("arm-none-eabi-gcc")
    if shutil.which("make") is None:
        pytest.skip("make is not installed")
    example = Path(__file__).resolve().parents[1] / "examples" / "embedded"
    folder = tmp_path / "embedded"
    shutil.copytree(example, folder)
    controller, _ = load_source(folder / "case2_1khz.toml")
    export_c(controller, "controller", folder / "generated", "single")
    built = subprocess.run(["make", "-C", str(folder), "control.elf"], capture_output=True, text=True, check=False)
    assert built.returncode == 0, built.stderr
    assert (folder / "control.elf").is_file() and "warning" not in built.stderr


@pytest.mark.parametrize("order", [1, 3, 5])
def test_other_orders_and_the_filtered_estimator_are_bit_identical(order: int) -> None:
    plant = fotsm.ExpressionSystem(order, f=f"0.5*sin(x{order}) - x1", d="0.1*sin(5*t)", b="1.5 + 0.5*cos(x1)")
    poles = [-2.0 - i for i in range(order)]
    estimator = fotsm.FilteredDifference(0.01, initial=0.1)
    manifold = fotsm.FOTSMManifold.from_poles(poles, alpha=0.8 if order < 5 else 0.95)
    network = fotsm.RBFNetwork.evenly_spaced(order + 1, 3)
    laws = [
        fotsm.ModelFreeController(manifold, network, k_eta=5, gamma=20, chi=5, Ts=1e-3, derivative=estimator, initial_u=0.3),
        fotsm.ModelBasedController(
            manifold, network, f=plant.f.source, b=plant.b.source, k_eta=3, gamma=20, Ts=1e-3, derivative=estimator
        ),
        fotsm.FengFOTSMController(
            manifold, f=plant.f.source, b=plant.b.source, T=2.0, k_d=0.5, k_T=0.2, eta=1.0, Ts=1e-3, derivative=estimator
        ),
        fotsm.LinearSlidingModeController(
            fotsm.beta_from_poles(poles[1:]) if order > 1 else [],
            K=2.0,
            q=1.0,
            boundary_layer=0.05,
            f=plant.f.source,
            b=plant.b.source,
            Ts=1e-3,
        ),
        fotsm.SuperTwistingController(
            fotsm.beta_from_poles(poles[1:]) if order > 1 else [], k1=3.0, k2=2.0, f=plant.f.source, b=plant.b.source, Ts=1e-3
        ),
    ]
    for i, controller in enumerate(laws):
        files = c_files(controller, f"order{order}_{i}")
        run = fotsm.Experiment(plant, controller, [0.5] * order, 2.0)
        assert_identical(compare(controller, load_c_controller(files), trajectory_samples(run)))
        assert_identical(compare(controller, load_c_controller(files), random_excursions(order, 0.5, seed=order)))


def test_a_run_that_diverges_is_compared_as_far_as_the_engine_ran_it() -> None:
    plant = fotsm.ExpressionSystem(2, f="50*x1 + 10*x2", b=1)
    controller = build_controller("model-free", plant, 1e-3, alpha="9/16", beta=[10, 7], k_eta=1, gamma=50, chi=5)
    run = fotsm.Experiment(plant, controller, [1.0, 0.0], 20.0)
    with pytest.raises(fotsm.SimulationError):
        fotsm.simulate(run)
    verification = verify_export(controller, c_files(controller, "unstable"), run)
    assert 0 < verification.trajectory.samples < 20000  # type: ignore[union-attr]
    assert verification.passed and verification.loop.max_state_difference == 0.0  # type: ignore[union-attr]
